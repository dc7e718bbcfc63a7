// Streaming encode: frames read, mapped and measured a chunk at a time give
// the bits of the whole-sequence encode, for every solver, regularization,
// term and coordinate system.

#include <cager/coordinates/coordinates.hpp>
#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/pc2.hpp>
#include <cager/pipeline.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <cctype>
#include <string>

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <tuple>

namespace {

using cager::Index;

// Frames served from a matrix, recording the largest read.
class CountingSource final : public cager::FrameSource {
 public:
  explicit CountingSource(const Eigen::MatrixXd& X) : X_(X) {}
  Index points() const override { return X_.rows(); }
  Index frames() const override { return X_.cols() / 3; }
  double fps() const override { return 24.0; }
  double start_frame() const override { return 0.0; }
  void read(Index first, Index count, Eigen::MatrixXd& out) override {
    if (first < 0 || count < 0 || first + count > frames()) throw cager::InvalidInputError("out of range");
    out = X_.middleCols(3 * first, 3 * count);
    largest_read = std::max(largest_read, count);
    frames_read += count;
  }
  std::string name() const override { return "test"; }
  Index largest_read = 0, frames_read = 0;

 private:
  const Eigen::MatrixXd& X_;
};

// A cage animation with noise on the points: no solver fits it exactly.
struct Noisy {
  cager::Mesh cage = cager::test::box(1.0, 1.0, 1.5, 2, 2, 3);
  Eigen::MatrixXd P_R = cager::test::random_points(300, -0.9, 0.9, 5);
  cager::Sequence seq;
  explicit Noisy(Index T) {
    P_R.col(2) *= 1.5;
    const Eigen::MatrixXd W = cager::compute_coordinates(cage.V, cage.F, P_R);
    seq.X = W * cager::test::animate_cage(cage.V, T, "bend");
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0.0, 1e-2);
    for (Index j = 0; j < seq.X.cols(); ++j)
      for (Index i = 0; i < seq.X.rows(); ++i) seq.X(i, j) += noise(rng);
  }
};

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_measures(const cager::SequenceMeasures& a, const cager::SequenceMeasures& b) {
  EXPECT_TRUE(same_bits(a.l2, b.l2));
  EXPECT_TRUE(same_bits(a.linf, b.linf));
  for (auto [x, y] : {std::pair{a.l2_mean, b.l2_mean}, std::pair{a.l2_max, b.l2_max},
                      std::pair{a.linf_mean, b.linf_mean}, std::pair{a.linf_max, b.linf_max},
                      std::pair{a.jitter, b.jitter}, std::pair{a.motion_jitter, b.motion_jitter},
                      std::pair{a.jitter_ratio, b.jitter_ratio}, std::pair{a.edge_stretch_max, b.edge_stretch_max},
                      std::pair{a.edge_stretch_p95, b.edge_stretch_p95},
                      std::pair{a.laplacian_ratio_max, b.laplacian_ratio_max}})
    EXPECT_TRUE(same_bits(x, y)) << x << " " << y;
}

void expect_same_encoding(const cager::EncodeResult& a, const cager::EncodeResult& b) {
  EXPECT_TRUE(same_bits(a.cages, b.cages));
  EXPECT_TRUE(same_bits(a.inverse.M, b.inverse.M));
  EXPECT_EQ(a.lawson.max_error, b.lawson.max_error);
  EXPECT_EQ(a.lawson.rms_error, b.lawson.rms_error);
  EXPECT_EQ(a.lawson.best, b.lawson.best);
  expect_same_measures(a.measures, b.measures);
  ASSERT_EQ(a.green_vertex_only.has_value(), b.green_vertex_only.has_value());
  if (a.green_vertex_only) expect_same_measures(*a.green_vertex_only, *b.green_vertex_only);
  const cager::ValidityResult &u = a.validity, &v = b.validity;
  EXPECT_EQ(u.outside, v.outside);
  EXPECT_EQ(u.folded, v.folded);
  EXPECT_EQ(u.self_intersections, v.self_intersections);
  EXPECT_EQ(u.degenerate_faces, v.degenerate_faces);
  EXPECT_EQ(u.exact_evaluations, v.exact_evaluations);
  EXPECT_TRUE(same_bits(Eigen::MatrixXd(u.winding_min), Eigen::MatrixXd(v.winding_min)));
  EXPECT_TRUE(same_bits(Eigen::MatrixXd(u.winding_max), Eigen::MatrixXd(v.winding_max)));
  EXPECT_EQ(u.frames_invalid, v.frames_invalid);
  EXPECT_TRUE(same_bits(u.outside_mean, v.outside_mean));
  EXPECT_EQ(a.enclose.outside_before, b.enclose.outside_before);
  EXPECT_EQ(a.enclose.outside_after, b.enclose.outside_after);
  EXPECT_EQ(a.enclose.rounds, b.enclose.rounds);
  EXPECT_EQ(a.enclose.reverted, b.enclose.reverted);
  EXPECT_EQ(a.corrections.points, b.corrections.points);
  EXPECT_EQ(a.corrections.offsets, b.corrections.offsets);
  EXPECT_EQ(a.corrections.columns, b.corrections.columns);
  EXPECT_EQ(a.corrections.values.size(), b.corrections.values.size());
  if (a.corrections.values.size() > 0 && a.corrections.values.size() == b.corrections.values.size()) {
    EXPECT_EQ(std::memcmp(a.corrections.values.data(), b.corrections.values.data(),
                          sizeof(float) * static_cast<std::size_t>(a.corrections.values.size())),
              0);
  }
}

using Case = std::tuple<cager::Solver, cager::Regularization, cager::TermKind, cager::CoordinateSystem>;

class StreamEncode : public ::testing::TestWithParam<Case> {};

TEST_P(StreamEncode, ChunksOfOneSevenAndTheWholeGiveTheSameBits) {
  const auto [solver, reg, term, system] = GetParam();
  const Noisy g(16);  // 16 = 2 x 7 + 2: a short last chunk
  cager::EncodeOptions o;
  o.solver = solver;
  o.inversion.regularization = reg;
  o.inversion.spectrum = 6;
  o.term = term;
  o.coordinates.system = system;
  o.reference_frame = 4;
  o.lawson.iterations = 3;
  o.chunk_frames = 0;
  const cager::EncodeResult whole = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  ASSERT_EQ(whole.cages.cols(), g.seq.X.cols());
  if (solver == cager::Solver::lawson) {
    EXPECT_GE(whole.lawson.max_error.size(), 2u);
  }
  for (Index chunk : {Index{1}, Index{7}, Index{16}}) {
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    o.chunk_frames = chunk;
    expect_same_encoding(whole, cager::encode(g.seq, g.cage.V, g.cage.F, o));
    if (chunk != 7) continue;
    // Through a source and a sink: the same unknowns, handed over in order,
    // never more than a chunk read at once.
    CountingSource source(g.seq.X);
    Eigen::MatrixXd sunk(whole.cages.rows(), 0);
    const cager::EncodeResult streamed =
        cager::encode(source, g.cage.V, g.cage.F, o, [&](Index first, cager::MatrixCRef U) {
          EXPECT_EQ(first * 3, sunk.cols());
          sunk.conservativeResize(Eigen::NoChange, sunk.cols() + U.cols());
          sunk.rightCols(U.cols()) = U;
        });
    EXPECT_EQ(streamed.cages.size(), 0);
    EXPECT_TRUE(same_bits(sunk, whole.cages));
    EXPECT_LE(source.largest_read, chunk);
    cager::EncodeResult with_cages = streamed;
    with_cages.cages = sunk;
    expect_same_encoding(whole, with_cages);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllSolvers, StreamEncode,
    ::testing::Combine(::testing::Values(cager::Solver::maxvol, cager::Solver::rect_maxvol, cager::Solver::lsq,
                                         cager::Solver::lawson),
                       ::testing::Values(cager::Regularization::none, cager::Regularization::global,
                                         cager::Regularization::spectral),
                       ::testing::Values(cager::TermKind::laplacian, cager::TermKind::previous,
                                         cager::TermKind::rotated, cager::TermKind::rigid),
                       ::testing::Values(cager::CoordinateSystem::mvc, cager::CoordinateSystem::green)),
    [](const ::testing::TestParamInfo<Case>& info) {
      std::string name = cager::to_string(std::get<0>(info.param)) + "_" + cager::to_string(std::get<1>(info.param)) +
                         "_" + cager::to_string(std::get<2>(info.param)) + "_" +
                         cager::to_string(std::get<3>(info.param));
      for (char& ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      return name;
    });

// The temporal term (each frame's cage pulled toward the frame before), the
// whole sequence at once.
cager::EncodeOptions temporal_options() {
  cager::EncodeOptions o;
  o.term = cager::TermKind::previous;
  o.inversion.regularization = cager::Regularization::global;
  o.inversion.mu = 1.0;
  o.reference_frame = 4;
  o.chunk_frames = 0;
  return o;
}

TEST(StreamEncode, TemporalTermChainsAcrossChunks) {
  // The temporal term really couples frames: a frame's unknowns depend on
  // the frame before, so chunk boundaries that broke the chain would show.
  const Noisy g(9);
  cager::EncodeOptions o = temporal_options();
  const cager::EncodeResult whole = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  ASSERT_GT(whole.inverse.previous.norm(), 0.0);
  cager::Sequence changed = g.seq;
  changed.X.middleCols(0, 3) *= 1.1;  // frame 0 only
  const cager::EncodeResult other = cager::encode(changed, g.cage.V, g.cage.F, o);
  EXPECT_GT((other.cages.middleCols(24, 3) - whole.cages.middleCols(24, 3)).norm(), 0.0);
  o.chunk_frames = 2;
  EXPECT_TRUE(same_bits(cager::encode(g.seq, g.cage.V, g.cage.F, o).cages, whole.cages));
}

TEST(StreamEncode, EnclosedCagesAreTheSameBitsWhateverTheChunkAndTheTemporalTermChainsTheFits) {
  // The frames' enclosure moves each fitted cage on its own; the temporal
  // term chains the fits, not the moved cages, so that a chunk boundary
  // cannot tell.
  const Noisy g(16);
  cager::EncodeOptions o = temporal_options();
  o.enclose.enabled = true;
  const cager::EncodeResult whole = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  ASSERT_EQ(whole.enclose.outside_before.size(), 16);
  ASSERT_GT(whole.enclose.outside_before.sum(), 0) << "nothing to enclose: the test would not test";
  EXPECT_LT(whole.enclose.outside_after.sum(), whole.enclose.outside_before.sum());
  EXPECT_EQ(whole.validity.outside, whole.enclose.outside_after);  // the measures are the moved cages'
  for (Index chunk : {Index{1}, Index{7}, Index{16}}) {
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    o.chunk_frames = chunk;
    expect_same_encoding(whole, cager::encode(g.seq, g.cage.V, g.cage.F, o));
  }
  o.enclose.enabled = false;
  o.chunk_frames = 0;
  const cager::EncodeResult fitted = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  EXPECT_EQ(fitted.enclose.outside_before.size(), 0);
  EXPECT_EQ(fitted.validity.outside, whole.enclose.outside_before);
  // Frames with no point outside keep their fitted cage, bit for bit.
  const Index V = g.cage.V.rows();
  for (Index t = 0; t < 16; ++t) {
    if (whole.enclose.outside_before(t) != 0) continue;
    EXPECT_TRUE(same_bits(Eigen::MatrixXd(whole.cages.block(0, 3 * t, V, 3)),
                          Eigen::MatrixXd(fitted.cages.block(0, 3 * t, V, 3))));
  }
}

TEST(StreamEncode, UntangledCagesAreTheSameBitsWhateverTheChunkAndAreTheOnesMeasured) {
  const Noisy g(16);
  cager::EncodeOptions o = temporal_options();
  o.untangle.enabled = true;
  const cager::EncodeResult whole = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  ASSERT_EQ(whole.untangle.outside_before.size(), 16);
  ASSERT_GT(whole.untangle.outside_before.sum() + whole.untangle.crossings_before.sum(), 0)
      << "nothing to untangle: the test would not test";
  EXPECT_LT(whole.untangle.outside_after.sum(), whole.untangle.outside_before.sum());
  EXPECT_EQ(whole.validity.outside, whole.untangle.outside_after);  // the measures are the moved cages'
  EXPECT_EQ(whole.validity.self_intersections, whole.untangle.crossings_after);
  for (Index chunk : {Index{1}, Index{7}, Index{16}}) {
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    o.chunk_frames = chunk;
    expect_same_encoding(whole, cager::encode(g.seq, g.cage.V, g.cage.F, o));
  }
}

TEST(StreamEncode, CorrectedCoordinatesAreTheSameBitsWhateverTheChunkAndDecodeAsMeasured) {
  // Two passes over the frames fit the corrections before the one that maps
  // and measures: every chunk size gives the same corrections, cages and
  // measures, and the decoders' W + S rebuilds what the measures measured.
  const Noisy g(16);
  cager::EncodeOptions o = temporal_options();
  o.corrections.linf = 0.01;
  o.corrections.rounds = 3;  // the refits too
  const cager::EncodeResult whole = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  ASSERT_GT(whole.corrections.size(), 0) << "nothing corrected: the test would not test";
  for (Index chunk : {Index{1}, Index{7}, Index{16}}) {
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    o.chunk_frames = chunk;
    CountingSource source(g.seq.X);
    expect_same_encoding(whole, cager::encode(source, g.cage.V, g.cage.F, o, cager::EncodeSink()));
    EXPECT_LE(source.largest_read, chunk);
  }
  EXPECT_TRUE(whole.refit);
  o.chunk_frames = 0;
  o.corrections.rounds = 1;
  const cager::EncodeResult once = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  o.corrections.linf = 0;
  const cager::EncodeResult plain = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  EXPECT_EQ(plain.corrections.size(), 0);
  // One round changes the coordinates, not the cages; the second fits the
  // cages again to W + S, which lowers the error further.
  EXPECT_FALSE(once.refit);
  EXPECT_TRUE(same_bits(plain.cages, once.cages));
  EXPECT_FALSE(same_bits(plain.cages, whole.cages));
  EXPECT_LT(whole.measures.l2_mean, once.measures.l2_mean);
  EXPECT_LT(whole.measures.linf_max, plain.measures.linf_max);
  EXPECT_LT(whole.measures.l2_mean, plain.measures.l2_mean);
  const Eigen::MatrixXd P_R = g.seq.frame(o.reference_frame);
  const Eigen::MatrixXd decoded = cager::decode(P_R, g.cage.V, g.cage.F, whole.cages, {}, std::nullopt, whole.corrections);
  const double diag = (P_R.colwise().maxCoeff() - P_R.colwise().minCoeff()).norm();
  double linf = 0;
  for (Index t = 0; t < 16; ++t)
    linf = std::max(linf, (decoded.middleCols(3 * t, 3) - g.seq.X.middleCols(3 * t, 3)).rowwise().norm().maxCoeff());
  EXPECT_NEAR(linf / diag, whole.measures.linf_max, 1e-9);
}

TEST(StreamEncode, LawsonFromASourceIsTheLawsonOfTheMatrix) {
  const Noisy g(11);
  const Eigen::MatrixXd W = cager::compute_coordinates(g.cage.V, g.cage.F, g.P_R);
  cager::LawsonOptions lo;
  lo.iterations = 4;
  const cager::LawsonResult a = cager::lawson_inverse(W, g.seq.X, cager::RegularizationTerm{}, Eigen::MatrixXd(), lo);
  for (Index chunk : {Index{1}, Index{4}, Index{0}}) {
    CountingSource source(g.seq.X);
    const cager::LawsonResult b = cager::lawson_inverse(W, source, chunk, cager::RegularizationTerm{}, Eigen::MatrixXd(), lo);
    EXPECT_TRUE(same_bits(a.inverse.M, b.inverse.M));
    EXPECT_EQ(a.trace.max_error, b.trace.max_error);
    EXPECT_EQ(a.trace.lower_bound, b.trace.lower_bound);
    EXPECT_TRUE(same_bits(a.trace.weights, b.trace.weights));
    // One pass over the frames per solve.
    EXPECT_EQ(source.frames_read, 11 * static_cast<Index>(a.trace.max_error.size()));
  }
}

TEST(StreamEncode, ANegativeChunkIsRefused) {
  const Noisy g(3);
  cager::EncodeOptions o;
  o.chunk_frames = -1;
  EXPECT_THROW(cager::encode(g.seq, g.cage.V, g.cage.F, o), cager::InvalidInputError);
}

}  // namespace

// A source that does not say it checks its values gets each chunk checked:
// a NaN in the last chunk only is an error naming the sequence, not a cage
// animation fitted to it.
TEST(StreamEncode, ANonFiniteValueOfASourceThatDoesNotCheckIsRefusedInAnyChunk) {
  Noisy g(9);
  g.seq.X(17, 3 * 8 + 1) = std::numeric_limits<double>::quiet_NaN();
  CountingSource source(g.seq.X);
  ASSERT_FALSE(source.values_checked());
  cager::EncodeOptions o;
  o.chunk_frames = 4;
  o.compute_measures = false;
  try {
    cager::encode(source, g.cage.V, g.cage.F, o, cager::EncodeSink());
    FAIL() << "a NaN in frame 8 was encoded";
  } catch (const cager::InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite value at row 17"), std::string::npos) << e.what();
  }
  // The in-memory sequence is checked once, whole, before its frames stream.
  EXPECT_THROW(cager::encode(g.seq, g.cage.V, g.cage.F, o), cager::InvalidInputError);
}

// A source handing its reads to another, counting which kind it was asked for.
class ForwardingSource final : public cager::FrameSource {
 public:
  explicit ForwardingSource(cager::FrameSource& base) : base_(base) {}
  Index points() const override { return base_.points(); }
  Index frames() const override { return base_.frames(); }
  double fps() const override { return base_.fps(); }
  double start_frame() const override { return base_.start_frame(); }
  bool values_checked() const override { return base_.values_checked(); }
  void read(Index first, Index count, Eigen::MatrixXd& out) override {
    base_.read(first, count, out);
    ++reads;
  }
  void read_rows(Index first, Index count, cager::IndexVectorCRef rows, Eigen::MatrixXd& out) override {
    base_.read_rows(first, count, rows, out);
    ++row_reads;
  }
  std::string name() const override { return base_.name(); }
  int reads = 0, row_reads = 0;

 private:
  cager::FrameSource& base_;
};

// With MaxVol (or rect_maxvol) and nothing measured, a PC2's frames are read
// at the solver's rows only: the cages are the bits of the full read's.
TEST(StreamEncode, TheHandleRowsAloneOfAPointCacheGiveTheCagesOfTheWholeFrames) {
  const cager::test::ScratchDir dir;
  const Noisy g(16);
  cager::write_pc2(dir.file("a.pc2"), g.seq.X);
  for (const cager::Solver solver : {cager::Solver::maxvol, cager::Solver::rect_maxvol}) {
    for (const cager::TermKind term :
         {cager::TermKind::laplacian, cager::TermKind::previous, cager::TermKind::rotated}) {
      SCOPED_TRACE(std::to_string(static_cast<int>(solver)) + " " + std::to_string(static_cast<int>(term)));
      cager::EncodeOptions o;
      o.solver = solver;
      o.term = term;
      if (term != cager::TermKind::laplacian) o.inversion.regularization = cager::Regularization::global;
      o.chunk_frames = 7;
      o.compute_measures = true;
      const auto file = cager::open_frame_source(dir.file("a.pc2"));
      ForwardingSource whole(*file);
      const cager::EncodeResult measured = cager::encode(whole, g.cage.V, g.cage.F, o, cager::EncodeSink());
      EXPECT_EQ(whole.row_reads, 0);
      o.compute_measures = false;
      ForwardingSource rows(*file);
      const cager::EncodeResult fitted = cager::encode(rows, g.cage.V, g.cage.F, o, cager::EncodeSink());
      EXPECT_EQ(rows.row_reads, 3);  // 16 frames by 7
      EXPECT_EQ(rows.reads, whole.reads - 3);  // the same reads (the reference frame, the rotated term's
                                               // passes) but the mapping pass's 3 chunks
      EXPECT_TRUE(same_bits(fitted.cages, measured.cages));
    }
  }
}
