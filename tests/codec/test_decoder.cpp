#include <cager/codec/decoder.hpp>
#include <cager/coordinates/green.hpp>
#include <cager/errors.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>

namespace cager {
namespace {

struct Scene {
  Mesh cage = test::box(1.0, 1.0, 1.5, 2, 2, 3);
  Eigen::MatrixXd P = test::random_points(700, -0.9, 0.9, 5);
  Eigen::MatrixXd cages;
  explicit Scene(const Eigen::RowVector3d& offset = Eigen::RowVector3d::Zero(), Index frames = 9) {
    P.col(2) *= 1.5;
    cages = test::animate_cage(cage.V, frames, "twist");
    // The same motion, moved away from the origin.
    cage.V.rowwise() += offset;
    P.rowwise() += offset;
    for (Index t = 0; t < frames; ++t) cages.middleCols(3 * t, 3).rowwise() += offset;
  }
  double extent() const { return bounding_box_diagonal(cage.V); }
};

TEST(FrameDecoder, AllFramesMatchTheFloat64DecodeFarBelowAQuantisationStep) {
  // Far from the origin too: the cages are taken relative to the cage's centroid.
  for (const Eigen::RowVector3d& offset : {Eigen::RowVector3d(0, 0, 0), Eigen::RowVector3d(1000, -2000, 500)}) {
    const Scene s(offset);
    const FrameDecoder d = make_frame_decoder(s.P, s.cage.V, s.cage.F);
    ASSERT_EQ(d.points(), s.P.rows());
    ASSERT_EQ(d.unknowns(), s.cage.V.rows());
    const Eigen::MatrixXd exact = decode(s.P, s.cage.V, s.cage.F, s.cages);
    const Eigen::MatrixXd fast = decode_frames(d, s.cages);
    const double step12 = s.extent() / 4095.0;
    const double error = (fast - exact).cwiseAbs().maxCoeff();
    EXPECT_LT(error, 1e-3 * step12) << offset;
    EXPECT_LT(error, 1e-6 * s.extent()) << offset;
  }
}

TEST(FrameDecoder, CagesFlyingFarAreDecodedInFloat64) {
  // Vertices a thousand cage extents away: float32 round-off would be about
  // 1e-4 of the extent; the float64 product keeps the points to round-off.
  Scene s;
  for (Index t = 0; t < s.cages.cols() / 3; ++t) s.cages.block(0, 3 * t, 3, 3) *= 1000.0 * (1 + t);
  const FrameDecoder d = make_frame_decoder(s.P, s.cage.V, s.cage.F);
  const Eigen::MatrixXd exact = decode(s.P, s.cage.V, s.cage.F, s.cages);
  const double scale = s.cages.cwiseAbs().maxCoeff();
  EXPECT_LT((decode_frames(d, s.cages) - exact).cwiseAbs().maxCoeff(), 1e-12 * scale);
}

TEST(FrameDecoder, ChunksInTheSequencesPrecisionAreTheBytesOfOneDecode) {
  // 1100 points: two full blocks of rows and a partial one.
  Scene s(Eigen::RowVector3d(3, -2, 1), 23);
  s.P = test::random_points(1100, -0.9, 0.9, 8);
  s.P.col(2) *= 1.5;
  s.P.rowwise() += Eigen::RowVector3d(3, -2, 1);
  const FrameDecoder d = make_frame_decoder(s.P, s.cage.V, s.cage.F);
  for (const bool fly : {false, true}) {
    Eigen::MatrixXd cages = s.cages;
    if (fly) cages.middleCols(3 * 11, 3) *= 1e5;  // one frame far away: all of them in float64
    const bool float64 = decodes_in_float64(d, cages);
    EXPECT_EQ(float64, fly);
    const Eigen::MatrixXd whole = decode_frames(d, cages);
    for (const Index chunk : {Index{1}, Index{7}}) {
      Eigen::MatrixXd pieces(whole.rows(), whole.cols());
      for (Index first = 0; first < 23; first += chunk) {
        const Index count = std::min<Index>(chunk, 23 - first);
        pieces.middleCols(3 * first, 3 * count) = decode_frames(d, cages.middleCols(3 * first, 3 * count), float64);
      }
      EXPECT_EQ(std::memcmp(pieces.data(), whole.data(), sizeof(double) * static_cast<std::size_t>(whole.size())), 0)
          << "chunk " << chunk << (fly ? " (float64)" : " (float32)");
    }
  }
}

TEST(FrameDecoder, OneFrameIsThatFrameOfAllFrames) {
  const Scene s;
  const FrameDecoder d = make_frame_decoder(s.P, s.cage.V, s.cage.F);
  const Eigen::MatrixXd all = decode_frames(d, s.cages);
  Eigen::MatrixXf P;
  for (Index t = 0; t < s.cages.cols() / 3; ++t) {
    decode_frame(d, s.cages.middleCols(3 * t, 3), P);
    ASSERT_EQ(P.rows(), s.P.rows());
    EXPECT_LT((P.cast<double>() - all.middleCols(3 * t, 3)).cwiseAbs().maxCoeff(), 1e-6 * s.extent()) << t;
  }
}

TEST(FrameDecoder, GivenWeightsAndGreenCoordinatesDecodeAsThePipeline) {
  const Scene s;
  const CoordinatesOptions green{.system = CoordinateSystem::green};
  const Eigen::MatrixXd F = compute_coordinates(s.cage.V, s.cage.F, s.P, green);
  Eigen::MatrixXd cages(F.cols(), s.cages.cols());
  for (Index t = 0; t < s.cages.cols() / 3; ++t)
    cages.middleCols(3 * t, 3) = cage_unknowns(CoordinateSystem::green, s.cages.middleCols(3 * t, 3), s.cage.F);
  const FrameDecoder d = make_frame_decoder(F, s.cage.V);
  EXPECT_EQ(d.unknowns(), s.cage.V.rows() + s.cage.F.rows());
  EXPECT_LT((decode_frames(d, cages) - F * cages).cwiseAbs().maxCoeff(), 1e-6 * s.extent());
}

TEST(FrameDecoder, OutputBytesDoNotDependOnTheThreadCount) {
  const Scene s(Eigen::RowVector3d(3, 1, 2), 20);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const FrameDecoder d = make_frame_decoder(s.P, s.cage.V, s.cage.F);
  const Eigen::MatrixXd one = decode_frames(d, s.cages);
  omp_set_num_threads(4);
  const Eigen::MatrixXd four = decode_frames(d, s.cages);
  omp_set_num_threads(threads);
  ASSERT_EQ(one.size(), four.size());
  EXPECT_EQ(std::memcmp(one.data(), four.data(), sizeof(double) * static_cast<std::size_t>(one.size())), 0);
}

TEST(FrameDecoder, RejectsBadShapesAndValues) {
  const Scene s;
  const FrameDecoder d = make_frame_decoder(s.P, s.cage.V, s.cage.F);
  EXPECT_THROW(decode_frames(d, s.cages.topRows(3)), InvalidInputError);
  EXPECT_THROW(decode_frames(d, s.cages.leftCols(4)), InvalidInputError);
  Eigen::MatrixXd bad = s.cages;
  bad(2, 5) = std::nan("");
  EXPECT_THROW(decode_frames(d, bad), InvalidInputError);
  Eigen::MatrixXf P;
  EXPECT_THROW(decode_frame(d, s.cages.leftCols(6), P), InvalidInputError);
  EXPECT_THROW(make_frame_decoder(Eigen::MatrixXd::Ones(5, 2), s.cage.V), InvalidInputError);
  Mesh open = s.cage;
  open.F.conservativeResize(open.F.rows() - 1, 3);
  EXPECT_THROW(make_frame_decoder(s.P, open.V, open.F), InvalidInputError);
}

TEST(FrameUnknowns, GreenVertexOnlyFramesGetTheGreenDeformationsFaceVectors) {
  const Scene s;
  const Index nv = s.cage.V.rows(), nt = s.cage.F.rows();
  EXPECT_TRUE(green_vertex_only(CoordinateSystem::green, nv + nt, nv, nt, nv));
  EXPECT_FALSE(green_vertex_only(CoordinateSystem::green, nv + nt, nv, nt, nv + nt));  // the fitted unknowns
  EXPECT_FALSE(green_vertex_only(CoordinateSystem::mvc, nv, nv, nt, nv));
  EXPECT_FALSE(green_vertex_only(CoordinateSystem::green, nv, nv, nt, nv));  // weights over the vertices only
  const Eigen::MatrixXd U = frame_unknowns(CoordinateSystem::green, nv + nt, s.cage.V, s.cage.F, s.cages);
  EXPECT_EQ(U, green_unknowns(s.cage.V, s.cage.F, s.cages));
  EXPECT_EQ(frame_unknowns(CoordinateSystem::mvc, nv, s.cage.V, s.cage.F, s.cages), s.cages);
  // Through the decoder: the same points as the pipeline's decode, which reads frames the same way.
  const CoordinatesOptions green{.system = CoordinateSystem::green};
  const FrameDecoder d = make_frame_decoder(s.P, s.cage.V, s.cage.F, green);
  const Eigen::MatrixXd fast = decode_frames(d, frame_unknowns(green.system, d.unknowns(), s.cage.V, s.cage.F, s.cages));
  const Eigen::MatrixXd exact = decode(s.P, s.cage.V, s.cage.F, s.cages, green);
  EXPECT_LT((fast - exact).cwiseAbs().maxCoeff(), 1e-5 * s.extent());
}

}  // namespace
}  // namespace cager
