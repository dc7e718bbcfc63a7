#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <limits>
#include <string>

namespace cager::test {
namespace {

/// n by 3T random values that are exactly float32 (so the round trip is exact).
Eigen::MatrixXd float_values(Index n, Index frames, unsigned seed) {
  return random_points(n * frames, -10, 10, seed).cast<float>().cast<double>().reshaped(n, 3 * frames);
}

/// A little-endian PC2 header as bytes.
std::string pc2_header(std::int32_t version, std::int32_t points, float start, float rate,
                       std::int32_t samples) {
  std::string h("POINTCACHE2", 12);
  auto put = [&](const void* p) { h.append(static_cast<const char*>(p), 4); };
  put(&version);
  put(&points);
  put(&start);
  put(&rate);
  put(&samples);
  return h;
}

TEST(Pc2, RoundTripIsBitExactForFloat32Values) {
  ScratchDir dir;
  const Eigen::MatrixXd X = float_values(37, 5, 3);
  const std::string path = dir.file("a.pc2");
  write_pc2(path, X, 10.0, 0.5);
  EXPECT_EQ(std::filesystem::file_size(path), 32u + 37u * 5u * 12u);
  const Sequence seq = read_pc2(path);
  EXPECT_EQ(seq.X, X);  // exact equality
  EXPECT_EQ(seq.start_frame, 10.0);
  EXPECT_EQ(seq.fps, 48.0);  // a sample every half frame of a 24 fps scene
  const Pc2Header h = read_pc2_header(path);
  EXPECT_EQ(h.points, 37);
  EXPECT_EQ(h.samples, 5);
  EXPECT_EQ(h.start_frame, 10.0f);
  EXPECT_EQ(h.sample_rate, 0.5f);
}

TEST(Pc2, LayoutIsTheDocumentedOne) {
  // Vertex j of frame k starts at byte 32 + 12 (k V + j), little-endian float32.
  ScratchDir dir;
  const Eigen::MatrixXd X = float_values(4, 3, 9);
  const std::string path = dir.file("a.pc2");
  write_pc2(path, X);
  const std::string bytes = read_bytes(path);
  ASSERT_EQ(bytes.substr(0, 12), std::string("POINTCACHE2", 12));
  EXPECT_EQ(bytes.substr(0, 32), pc2_header(1, 4, 0.0f, 1.0f, 3));
  for (Index k = 0; k < 3; ++k)
    for (Index j = 0; j < 4; ++j)
      for (Index c = 0; c < 3; ++c) {
        float f = 0;
        std::memcpy(&f, bytes.data() + 32 + 12 * (k * 4 + j) + 4 * c, 4);
        EXPECT_EQ(f, static_cast<float>(X(j, 3 * k + c)));
      }
}

TEST(Pc2, ValuesAreRoundedToFloat32) {
  ScratchDir dir;
  const Eigen::MatrixXd X = random_points(10, -1, 1, 4).reshaped(10, 3);
  write_pc2(dir.file("a.pc2"), X);
  EXPECT_EQ(read_pc2(dir.file("a.pc2")).X, X.cast<float>().cast<double>());
}

TEST(Pc2, StreamsFrameRanges) {
  ScratchDir dir;
  const Eigen::MatrixXd X = float_values(11, 7, 5);
  const std::string path = dir.file("a.pc2");
  write_pc2(path, X);
  for (Index first = 0; first <= 7; ++first)
    for (Index count = 0; first + count <= 7; ++count)
      ASSERT_EQ(read_pc2_frames(path, first, count), X.middleCols(3 * first, 3 * count))
          << first << " " << count;
  EXPECT_THROW(read_pc2_frames(path, 5, 3), InvalidInputError);
  EXPECT_THROW(read_pc2_frames(path, -1, 1), InvalidInputError);
  EXPECT_THROW(read_pc2_frames(path, 0, -1), InvalidInputError);
}

TEST(Pc2, EmptyCaches) {
  ScratchDir dir;
  write_pc2(dir.file("none.pc2"), Eigen::MatrixXd(0, 9));
  EXPECT_EQ(read_pc2(dir.file("none.pc2")).X.cols(), 9);
  write_pc2(dir.file("zero.pc2"), Eigen::MatrixXd(5, 0));
  const Sequence s = read_pc2(dir.file("zero.pc2"));
  EXPECT_EQ(s.points(), 5);
  EXPECT_EQ(s.frames(), 0);
}

TEST(Pc2, SequenceIoDispatchesOnExtension) {
  ScratchDir dir;
  Sequence seq;
  seq.X = float_values(6, 4, 8);
  seq.start_frame = 3;
  // The default 24 fps is PC2's usual sample rate 1.
  write_sequence(dir.file("s.PC2"), seq, Eigen::MatrixXi(0, 3));
  EXPECT_EQ(read_pc2_header(dir.file("s.PC2")).sample_rate, 1.0f);
  Sequence back = read_sequence(dir.file("s.PC2"));
  EXPECT_EQ(back.X, seq.X);
  EXPECT_EQ(back.fps, 24.0);
  EXPECT_EQ(back.start_frame, 3.0);
  seq.fps = 12.0;
  write_sequence(dir.file("s.pc2"), seq, Eigen::MatrixXi(0, 3));
  EXPECT_EQ(read_pc2_header(dir.file("s.pc2")).sample_rate, 2.0f);
  back = read_sequence(dir.file("s.pc2"));
  EXPECT_EQ(back.fps, 12.0);
  seq.fps = 0.0;
  EXPECT_THROW(write_sequence(dir.file("t.pc2"), seq, Eigen::MatrixXi(0, 3)), InvalidInputError);
}

TEST(Pc2, WriteRejectsBadInput) {
  ScratchDir dir;
  Eigen::MatrixXd X = float_values(3, 2, 1);
  EXPECT_THROW(write_pc2(dir.file("a.pc2"), X.leftCols(5)), InvalidInputError);
  X(1, 4) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(write_pc2(dir.file("a.pc2"), X), InvalidInputError);
  X(1, 4) = 1e39;  // finite as a double, infinite as a float
  EXPECT_THROW(write_pc2(dir.file("a.pc2"), X), InvalidInputError);
  X(1, 4) = 0;
  EXPECT_THROW(write_pc2(dir.file("a.pc2"), X, 0.0, 0.0), InvalidInputError);
  EXPECT_THROW(write_pc2(dir.file("a.pc2"), X, std::nan(""), 1.0), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir.file("a.pc2")));
}

TEST(Pc2, MissingFileIsIoError) {
  ScratchDir dir;
  const std::string path = dir.file("absent.pc2");
  expect_io_error([&] { read_pc2(path); }, path);
  expect_io_error([&] { read_pc2_header(path); }, path);
  expect_io_error([&] { read_pc2_frames(path, 0, 1); }, path);
}

class Pc2Rejects : public ::testing::Test {
 protected:
  /// Writes `bytes`, expects read_pc2, read_pc2_header and read_pc2_frames to
  /// reject them (the header-only read is skipped when `header_ok`).
  void expect_rejected(const std::string& bytes, const std::string& fragment,
                       bool header_ok = false) {
    const std::string path = dir_.file("bad.pc2");
    write_bytes(path, bytes);
    expect_format_error([&] { read_pc2(path); }, path, 0, fragment);
    if (!header_ok) {
      expect_format_error([&] { read_pc2_header(path); }, path, 0, fragment);
      expect_format_error([&] { read_pc2_frames(path, 0, 0); }, path, 0, fragment);
    }
  }
  ScratchDir dir_;
};

TEST_F(Pc2Rejects, WrongMagic) {
  std::string bytes = pc2_header(1, 1, 0, 1, 1) + std::string(12, '\0');
  bytes[5] = 'X';
  expect_rejected(bytes, "not a PC2 file");
}

TEST_F(Pc2Rejects, WrongVersion) {
  expect_rejected(pc2_header(2, 1, 0, 1, 1) + std::string(12, '\0'), "version 2");
}

TEST_F(Pc2Rejects, NegativeCounts) {
  expect_rejected(pc2_header(1, -1, 0, 1, 1), "negative point count");
  expect_rejected(pc2_header(1, 1, 0, 1, -5), "negative sample count");
}

TEST_F(Pc2Rejects, BadTiming) {
  expect_rejected(pc2_header(1, 0, std::nanf(""), 1, 0), "start frame");
  expect_rejected(pc2_header(1, 0, 0, 0, 0), "sample rate");
}

TEST_F(Pc2Rejects, TruncatedHeader) {
  expect_rejected(pc2_header(1, 1, 0, 1, 1).substr(0, 20), "the file has 20 bytes");
  expect_rejected("", "the file has 0 bytes");
}

TEST_F(Pc2Rejects, TruncatedDataSaysExpectedAndActualBytes) {
  const std::string bytes = pc2_header(1, 3, 0, 1, 2) + std::string(3 * 2 * 12 - 1, '\0');
  expect_rejected(bytes, "truncated PC2 file: 3 points and 2 samples need 104 bytes, the file has 103");
}

TEST_F(Pc2Rejects, TrailingBytes) {
  expect_rejected(pc2_header(1, 1, 0, 1, 1) + std::string(13, '\0'), "oversized");
}

TEST_F(Pc2Rejects, HugeCountsWithoutAllocating) {
  // 2^31 - 1 points and samples would need about 5.5e19 bytes: refused from the
  // size check alone, before any allocation.
  const std::int32_t big = std::numeric_limits<std::int32_t>::max();
  expect_rejected(pc2_header(1, big, 0, 1, big) + std::string(24, '\0'), "need more than 2^64 bytes");
  expect_rejected(pc2_header(1, big, 0, 1, 4), "truncated");
}

TEST_F(Pc2Rejects, NonFiniteValueNamesFrameAndPoint) {
  const Eigen::MatrixXd X = float_values(5, 4, 2);
  write_pc2(dir_.file("ok.pc2"), X);
  std::string bytes = read_bytes(dir_.file("ok.pc2"));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(&bytes[32 + 12 * (2 * 5 + 3) + 8], &nan, 4);  // frame 2, point 3, z
  std::memcpy(&bytes[32 + 12 * (3 * 5 + 1)], &inf, 4);      // frame 3, point 1, x
  expect_rejected(bytes, "non-finite value at frame 2, point 3", true);
  const std::string path = dir_.file("bad.pc2");
  EXPECT_EQ(read_pc2_frames(path, 0, 2), X.leftCols(6));  // frames before are fine
  expect_format_error([&] { read_pc2_frames(path, 3, 1); }, path, 0, "frame 3, point 1");
  // The streaming source checks as it decodes, and says so: the encode then
  // does not scan its frames a second time.
  const std::unique_ptr<cager::FrameSource> source = cager::open_frame_source(path);
  EXPECT_TRUE(source->values_checked());
  Eigen::MatrixXd frames;
  expect_format_error([&] { source->read(1, 3, frames); }, path, 0, "frame 2, point 3");
}

// Real data: reference.obj prints frame 0 with %.9g, so its vertices must
// parse to exactly the float32 values of frame 0 of animation.pc2.
TEST(Pc2RealData, HorseGallopReferenceEqualsFrameZero) {
  const std::string dir = shared_dataset("horse-gallop");
  if (dir.empty()) GTEST_SKIP() << "shared data absent";
  const Mesh ref = read_obj(dir + "/reference.obj");
  EXPECT_EQ(ref.V.rows(), 8431);
  EXPECT_EQ(ref.F.rows(), 16843);
  const Pc2Header h = read_pc2_header(dir + "/animation.pc2");
  EXPECT_EQ(h.points, 8431);
  EXPECT_EQ(h.samples, 48);
  EXPECT_EQ(h.start_frame, 0.0f);
  EXPECT_EQ(h.sample_rate, 1.0f);
  const Sequence seq = read_pc2(dir + "/animation.pc2");
  EXPECT_EQ(seq.fps, 24.0);
  ASSERT_EQ(seq.points(), 8431);
  ASSERT_EQ(seq.frames(), 48);
  EXPECT_EQ(ref.V.cast<float>(), seq.frame(0).cast<float>());
  EXPECT_EQ(ref.V.cast<float>().cast<double>(), seq.frame(0));
  EXPECT_EQ(read_pc2_frames(dir + "/animation.pc2", 47, 1), seq.frame(47));
  EXPECT_GE(ref.F.minCoeff(), 0);
  EXPECT_LT(ref.F.maxCoeff(), 8431);
}

}  // namespace
}  // namespace cager::test
