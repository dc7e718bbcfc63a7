// Frame sources and sinks against the whole-sequence readers and writers:
// the same values and the same bytes whatever the chunk.

#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/mdd.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/obj_sequence.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace cager {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

/// A deforming icosphere: n points, T frames, irregular values.
Sequence wobbling(Index frames) {
  const Mesh sphere = test::icosphere(1);
  Sequence seq;
  seq.X.resize(sphere.V.rows(), 3 * frames);
  for (Index t = 0; t < frames; ++t)
    for (Index i = 0; i < sphere.V.rows(); ++i)
      for (int c = 0; c < 3; ++c)
        seq.X(i, 3 * t + c) = sphere.V(i, c) * (1.0 + 0.1 * std::sin(0.37 * static_cast<double>(t) + i + c)) + 0.01 * t;
  seq.fps = 30.0;
  seq.start_frame = 5.0;
  return seq;
}

/// The whole source read by chunks of `chunk` frames (0: all at once).
Eigen::MatrixXd read_by_chunks(FrameSource& source, Index chunk) {
  const Index T = source.frames();
  if (chunk <= 0) chunk = std::max<Index>(T, 1);
  Eigen::MatrixXd X(source.points(), 3 * T);
  Eigen::MatrixXd part;
  for (Index first = 0; first < T; first += chunk) {
    const Index count = std::min(chunk, T - first);
    source.read(first, count, part);
    EXPECT_EQ(part.rows(), source.points());
    EXPECT_EQ(part.cols(), 3 * count);
    X.middleCols(3 * first, 3 * count) = part;
  }
  return X;
}

void expect_source_matches_read_sequence(const std::string& path, const SequenceReadOptions& options = {}) {
  const Sequence whole = read_sequence(path, options);
  for (const Index chunk : {Index{1}, Index{7}, Index{0}}) {
    SCOPED_TRACE(path + " chunk " + std::to_string(chunk));
    const auto source = open_frame_source(path, options);
    ASSERT_EQ(source->points(), whole.points());
    ASSERT_EQ(source->frames(), whole.frames());
    EXPECT_EQ(source->fps(), whole.fps);
    EXPECT_EQ(source->start_frame(), whole.start_frame);
    const Eigen::MatrixXd X = read_by_chunks(*source, chunk);
    EXPECT_TRUE(X == whole.X) << "largest difference " << (X - whole.X).cwiseAbs().maxCoeff();
  }
}

/// Every regular file under `dir` (relative name -> bytes), sorted.
std::vector<std::pair<std::string, std::string>> folder_bytes(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& entry : fs::directory_iterator(dir))
    out.emplace_back(entry.path().filename().string(), test::read_bytes(entry.path().string()));
  std::sort(out.begin(), out.end());
  return out;
}

void write_by_chunks(const std::string& path, const Sequence& seq, const Eigen::MatrixXi& F, Index chunk) {
  const FrameSinkInfo info{.points = seq.points(), .frames = seq.frames(), .fps = seq.fps,
                           .start_frame = seq.start_frame};
  const auto sink = open_frame_sink(path, info, F);
  const Index T = seq.frames();
  if (chunk <= 0) chunk = std::max<Index>(T, 1);
  for (Index first = 0; first < T; first += chunk)
    sink->write(seq.X.middleCols(3 * first, 3 * std::min(chunk, T - first)));
  sink->commit();
}

TEST(FrameSource, PointCachesObjFramesAndGltfEqualReadSequenceForEveryChunk) {
  ScratchDir dir;
  const Sequence seq = wobbling(23);
  const Mesh sphere = test::icosphere(1);
  write_sequence(dir.file("a.pc2"), seq, sphere.F);
  write_sequence(dir.file("a.mdd"), seq, sphere.F);
  write_sequence(dir.file("a.glb"), seq, sphere.F);
  write_sequence(dir.file("frames"), seq, sphere.F);
  expect_source_matches_read_sequence(dir.file("a.pc2"));
  expect_source_matches_read_sequence(dir.file("a.mdd"));
  expect_source_matches_read_sequence(dir.file("frames"));
  expect_source_matches_read_sequence(dir.file("frames/frame_*.obj"));
  expect_source_matches_read_sequence(dir.file("a.glb"));
  // baked between the keys: frames that are not the stored ones
  expect_source_matches_read_sequence(dir.file("a.glb"), {.gltf_fps = 37.0});
}

TEST(FrameSource, SequenceSourceHandsOutColumnsAndChecksRanges) {
  const Sequence seq = wobbling(9);
  const auto source = sequence_frame_source(seq, "memory");
  EXPECT_EQ(source->fps(), 30.0);
  EXPECT_EQ(source->start_frame(), 5.0);
  EXPECT_TRUE(read_by_chunks(*source, 7) == seq.X);
  Eigen::MatrixXd out;
  EXPECT_THROW(source->read(8, 2, out), InvalidInputError);
  EXPECT_THROW(source->read(-1, 1, out), InvalidInputError);
  source->read(9, 0, out);  // an empty range at the end is inside
  EXPECT_EQ(out.cols(), 0);
}

TEST(FrameSource, BadFilesAndRangesAreTheDocumentedErrors) {
  ScratchDir dir;
  const Sequence seq = wobbling(5);
  const Mesh sphere = test::icosphere(1);
  write_sequence(dir.file("a.pc2"), seq, sphere.F);
  // a truncated PC2 is refused at open, as read_pc2_header refuses it
  std::string bytes = test::read_bytes(dir.file("a.pc2"));
  test::write_bytes(dir.file("cut.pc2"), bytes.substr(0, bytes.size() - 5));
  test::expect_format_error([&] { open_frame_source(dir.file("cut.pc2")); }, dir.file("cut.pc2"), 0, "truncated");
  // a range outside the frames
  const auto source = open_frame_source(dir.file("a.pc2"));
  Eigen::MatrixXd out;
  EXPECT_THROW(source->read(3, 3, out), InvalidInputError);
  // a NaN names the file, the frame and the point
  Sequence nan = seq;
  nan.X(4, 3 * 3 + 1) = 0.0;
  write_sequence(dir.file("nan.pc2"), nan, sphere.F);
  bytes = test::read_bytes(dir.file("nan.pc2"));
  const float qnan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bytes.data() + 32 + (3 * sphere.V.rows() + 4) * 12 + 4, &qnan, 4);
  test::write_bytes(dir.file("nan.pc2"), bytes);
  const auto bad = open_frame_source(dir.file("nan.pc2"));
  bad->read(0, 3, out);  // the frames before it read
  test::expect_format_error([&] { bad->read(2, 2, out); }, dir.file("nan.pc2"), 0, "frame 3, point 4");
  // an OBJ frame with another vertex count names that file
  write_sequence(dir.file("frames"), seq, sphere.F);
  write_obj(dir.file("frames/frame_0003.obj"), sphere.V.topRows(5), Eigen::MatrixXi(0, 3));
  const auto obj = open_frame_source(dir.file("frames"));
  obj->read(0, 3, out);
  test::expect_format_error([&] { obj->read(1, 4, out); }, dir.file("frames/frame_0003.obj"), 0, "has 5 vertices");
}

// read_rows: read()'s values at the rows asked for, bit for bit, in every
// container (PC2 and MDD decode only those rows, the others go through the
// default), and a NaN or an infinity in a row not asked for is still the
// FormatError of read().
TEST(FrameSource, ReadRowsIsReadAtThoseRowsAndStillChecksEveryValue) {
  ScratchDir dir;
  const Sequence seq = wobbling(6);
  const Mesh sphere = test::icosphere(1);
  const Index n = seq.points();
  Eigen::VectorXi rows(4);
  rows << 7, 0, n - 1, 7;  // any order, repeats allowed
  for (const char* name : {"a.pc2", "a.mdd", "frames"}) {
    SCOPED_TRACE(name);
    write_sequence(dir.file(name), seq, sphere.F);
    const auto source = open_frame_source(dir.file(name));
    Eigen::MatrixXd all, some;
    source->read(1, 4, all);
    source->read_rows(1, 4, rows, some);
    ASSERT_EQ(some.rows(), rows.size());
    ASSERT_EQ(some.cols(), 12);
    for (Index i = 0; i < rows.size(); ++i)
      EXPECT_EQ(some.row(i), all.row(rows(i))) << "row " << rows(i);
    Eigen::VectorXi outside(1);
    outside << static_cast<int>(n);
    EXPECT_THROW(source->read_rows(0, 1, outside, some), InvalidInputError);
    EXPECT_THROW(source->read_rows(5, 2, rows, some), InvalidInputError);
  }
  // A bad value at point 3 of frame 2, which rows does not hold: in x as a
  // NaN (PC2, little-endian) and in z as an infinity (MDD, big-endian).
  const float qnan = std::numeric_limits<float>::quiet_NaN();
  std::string bytes = test::read_bytes(dir.file("a.pc2"));
  std::memcpy(bytes.data() + 32 + (2 * n + 3) * 12, &qnan, 4);
  test::write_bytes(dir.file("nan.pc2"), bytes);
  bytes = test::read_bytes(dir.file("a.mdd"));
  const float inf = std::numeric_limits<float>::infinity();
  unsigned char be[4];
  std::memcpy(be, &inf, 4);
  std::reverse(be, be + 4);
  std::memcpy(bytes.data() + 8 + 4 * 6 + (2 * n + 3) * 12 + 8, be, 4);
  test::write_bytes(dir.file("inf.mdd"), bytes);
  for (const char* name : {"nan.pc2", "inf.mdd"}) {
    SCOPED_TRACE(name);
    const auto bad = open_frame_source(dir.file(name));
    Eigen::MatrixXd some;
    bad->read_rows(0, 2, rows, some);  // the frames before it read
    test::expect_format_error([&] { bad->read_rows(1, 3, rows, some); }, dir.file(name), 0, "frame 2, point 3");
  }
}

TEST(FrameSink, ChunkedWritesAreByteIdenticalToWriteSequence) {
  ScratchDir dir;
  const Sequence seq = wobbling(23);
  const Mesh sphere = test::icosphere(1);
  for (const std::string ext : {".pc2", ".mdd", ".gltf", ".glb"}) {
    write_sequence(dir.file("whole" + ext), seq, sphere.F);
    const std::string expected = test::read_bytes(dir.file("whole" + ext));
    ASSERT_FALSE(expected.empty());
    for (const Index chunk : {Index{1}, Index{7}, Index{0}}) {
      SCOPED_TRACE(ext + " chunk " + std::to_string(chunk));
      const std::string path = dir.file("chunk" + std::to_string(chunk) + ext);
      write_by_chunks(path, seq, sphere.F, chunk);
      EXPECT_TRUE(test::read_bytes(path) == expected);
    }
  }
  write_sequence(dir.file("whole_frames"), seq, sphere.F);
  const auto expected = folder_bytes(dir.path() / "whole_frames");
  ASSERT_EQ(expected.size(), 23u);
  for (const Index chunk : {Index{1}, Index{7}, Index{0}}) {
    SCOPED_TRACE("OBJ chunk " + std::to_string(chunk));
    const std::string path = dir.file("frames" + std::to_string(chunk) + "/");
    write_by_chunks(path, seq, sphere.F, chunk);
    EXPECT_TRUE(folder_bytes(path) == expected);
  }
  // into an existing folder: the frames are overwritten, the rest is kept
  test::write_bytes(dir.file("frames7/notes.txt"), "kept");
  write_by_chunks(dir.file("frames7"), seq, sphere.F, 7);
  EXPECT_EQ(folder_bytes(dir.path() / "frames7").size(), 24u);
  // nothing but the outputs is left in the folder (no temporary, no staging)
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".staging."), std::string::npos) << entry.path();
}

// A glTF sink holds no frame: its targets go to a temporary file, copied
// into the GLB's buffer or base64-encoded into the .gltf's at commit. Here
// the buffer is over a MiB, so the encoding runs in several pieces, and the
// frames read back are the float32 ones in both containers.
TEST(FrameSink, GltfWrittenFrameByFrameReadsBackThroughEveryBufferPiece) {
  ScratchDir dir;
  const Mesh sphere = test::icosphere(3);
  const Index T = 150;
  Sequence seq;
  seq.X.resize(sphere.V.rows(), 3 * T);
  for (Index t = 0; t < T; ++t)
    seq.X.middleCols(3 * t, 3) = sphere.V * (1.0 + 0.2 * std::sin(0.1 * static_cast<double>(t)));
  seq.fps = 25.0;
  const Eigen::MatrixXd rounded = seq.X.cast<float>().cast<double>();
  for (const std::string name : {"big.gltf", "big.glb"}) {
    SCOPED_TRACE(name);
    write_by_chunks(dir.file(name), seq, sphere.F, 11);
    EXPECT_GT(fs::file_size(dir.file(name)), std::uintmax_t{1} << 20);
    const Sequence back = read_sequence(dir.file(name), {.gltf_fps = 25.0});  // baked at the written rate
    ASSERT_EQ(back.X.rows(), seq.X.rows());
    ASSERT_EQ(back.X.cols(), seq.X.cols());
    // frame t is frame 0 plus its target, both float32
    EXPECT_LT((back.X - rounded).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_EQ(back.fps, 25.0);
  }
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  // A GLB's 32-bit lengths: 100,000 points and 1,000 frames (1.2 GB of
  // targets) fit, 10,000 frames do not, refused at open with nothing written.
  const Eigen::MatrixXi none(0, 3);
  EXPECT_NO_THROW(open_frame_sink(dir.file("fits.glb"), {.points = 100000, .frames = 1000, .fps = 24.0}, none));
  EXPECT_THROW(open_frame_sink(dir.file("huge.glb"), {.points = 100000, .frames = 10000, .fps = 24.0}, none),
               InvalidInputError);
  EXPECT_NO_THROW(open_frame_sink(dir.file("huge.gltf"), {.points = 100000, .frames = 10000, .fps = 24.0}, none));
  EXPECT_FALSE(fs::exists(dir.file("huge.glb")));
}

TEST(FrameSink, MddWithGivenFrameTimesIsWriteMddWithTimes) {
  ScratchDir dir;
  const Sequence seq = wobbling(9);
  const std::vector<double> times = {0.0, 0.1, 0.25, 0.3, 0.5, 0.55, 0.9, 1.0, 1.7};
  write_mdd_with_times(dir.file("whole.mdd"), seq.X, times);
  const FrameSinkInfo info{.points = seq.points(), .frames = 9, .fps = 24.0, .start_frame = 0.0};
  const Eigen::MatrixXi F(0, 3);
  const auto sink = open_frame_sink(dir.file("chunks.mdd"), info, F, times);
  sink->write(seq.X.leftCols(3 * 4));
  sink->write(seq.X.rightCols(3 * 5));
  sink->commit();
  EXPECT_TRUE(test::read_bytes(dir.file("chunks.mdd")) == test::read_bytes(dir.file("whole.mdd")));
  EXPECT_THROW(open_frame_sink(dir.file("short.mdd"), info, F, {0.0, 1.0}), InvalidInputError);
}

TEST(FrameSink, WrongShapesCountsAndValuesAreRefused) {
  ScratchDir dir;
  const Sequence seq = wobbling(4);
  const Mesh sphere = test::icosphere(1);
  const FrameSinkInfo info{.points = seq.points(), .frames = 4, .fps = 24.0, .start_frame = 0.0};
  for (const std::string name : {"a.pc2", "a.mdd", "a.glb", "objs"}) {
    SCOPED_TRACE(name);
    const auto sink = open_frame_sink(dir.file(name), info, sphere.F);
    EXPECT_THROW(sink->write(seq.X.topRows(3).leftCols(3)), InvalidInputError);  // rows
    EXPECT_THROW(sink->write(seq.X.leftCols(4)), InvalidInputError);             // columns
    sink->write(seq.X.leftCols(9));
    EXPECT_THROW(sink->write(seq.X.leftCols(6)), InvalidInputError);  // more than announced
    EXPECT_THROW(sink->commit(), InvalidInputError);                  // fewer than announced
  }
  Eigen::MatrixXd bad = seq.X.leftCols(3);
  bad(2, 1) = std::numeric_limits<double>::infinity();
  const auto pc2 = open_frame_sink(dir.file("b.pc2"), info, sphere.F);
  EXPECT_THROW(pc2->write(bad), InvalidInputError);
  EXPECT_THROW(open_frame_sink(dir.file("c.pc2"), {.points = 3, .frames = 1, .fps = 0.0, .start_frame = 0.0}, sphere.F),
               InvalidInputError);
  EXPECT_THROW(open_frame_sink(dir.file("c.abc"), info, sphere.F), InvalidInputError);
}

TEST(FrameSink, ASinkDestroyedWithoutCommitLeavesNothing) {
  ScratchDir dir;
  const Sequence seq = wobbling(6);
  const Mesh sphere = test::icosphere(1);
  const FrameSinkInfo info{.points = seq.points(), .frames = 6, .fps = 24.0, .start_frame = 0.0};
  for (const std::string name : {"a.pc2", "a.mdd", "a.gltf", "objs", "deeper/objs/"}) {
    SCOPED_TRACE(name);
    {
      const auto sink = open_frame_sink(dir.file(name), info, sphere.F);
      sink->write(seq.X.leftCols(12));
      sink->write(seq.X.rightCols(6));
    }
    EXPECT_FALSE(fs::exists(dir.file(name)));
  }
  for (const auto& entry : fs::recursive_directory_iterator(dir.path()))
    EXPECT_TRUE(entry.is_directory()) << entry.path();  // no file anywhere
}

}  // namespace
}  // namespace cager
