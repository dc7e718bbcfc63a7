#include <cager/measures/enclosure.hpp>
#include <cager/mesh.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "support/shapes.hpp"

namespace cager {
namespace {

// Points of [lo, hi]^3 with max |coordinate| > `outside_of` (outside the cube [-outside_of, outside_of]^3).
Eigen::MatrixXd points_outside_box(Index n, double outside_of, double hi, unsigned seed) {
  const Eigen::MatrixXd R = test::random_points(4 * n, -hi, hi, seed);
  Eigen::MatrixXd P(n, 3);
  Index k = 0;
  for (Index i = 0; i < R.rows() && k < n; ++i)
    if (R.row(i).cwiseAbs().maxCoeff() > outside_of) P.row(k++) = R.row(i);
  return P.topRows(k);
}

Eigen::MatrixXi flip(const Eigen::MatrixXi& F) {
  Eigen::MatrixXi G = F;
  G.col(1) = F.col(2);
  G.col(2) = F.col(1);
  return G;
}

TEST(Enclosure, OneInsideZeroOutsideClosedCages) {
  for (const Mesh& cage : {test::cube(), test::icosphere(2), test::tetrahedron()}) {
    const Eigen::MatrixXd in = test::random_points_in_ball(500, 0.3, 3);  // inside all three
    const Eigen::VectorXd w_in = winding_numbers(cage.V, cage.F, in);
    EXPECT_LT((w_in.array() - 1.0).abs().maxCoeff(), 1e-10);
    const Eigen::MatrixXd out = points_outside_box(500, 2.0, 5.0, 4);
    const Eigen::VectorXd w_out = winding_numbers(cage.V, cage.F, out);
    EXPECT_LT(w_out.cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(Enclosure, HalfOnTheSurface) {
  const Mesh cube = test::cube();
  Eigen::MatrixXd P(cube.F.rows(), 3);
  for (Index f = 0; f < cube.F.rows(); ++f)  // a point strictly inside each face
    P.row(f) = 0.2 * cube.V.row(cube.F(f, 0)) + 0.3 * cube.V.row(cube.F(f, 1)) + 0.5 * cube.V.row(cube.F(f, 2));
  const Eigen::VectorXd w = winding_numbers(cube.V, cube.F, P);
  EXPECT_LT((w.array() - 0.5).abs().maxCoeff(), 1e-10);
}

TEST(Enclosure, MinusOneForAnInvertedCage) {
  const Mesh cage = test::icosphere(1);
  const Eigen::MatrixXi inverted = flip(cage.F);
  const Eigen::VectorXd w = winding_numbers(cage.V, inverted, test::random_points_in_ball(200, 0.5, 5));
  EXPECT_LT((w.array() + 1.0).abs().maxCoeff(), 1e-10);
  EXPECT_EQ(enclosure(cage.V, inverted, test::random_points_in_ball(200, 0.5, 5)).outside, 200);
}

TEST(Enclosure, InvariantUnderRigidMotion) {
  const Mesh cage = test::box(1.0, 0.6, 0.8, 3, 2, 2);
  const Eigen::MatrixXd P = test::random_points(1000, -1.5, 1.5, 9);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::RowVector3d t(10.0, -4.0, 2.5);
  const Eigen::MatrixXd C2 = (cage.V * R.transpose()).rowwise() + t;
  const Eigen::MatrixXd P2 = (P * R.transpose()).rowwise() + t;
  const Eigen::VectorXd w = winding_numbers(cage.V, cage.F, P), w2 = winding_numbers(C2, cage.F, P2);
  EXPECT_LT((w - w2).cwiseAbs().maxCoeff(), 1e-9);
  const EnclosureResult e = enclosure(cage.V, cage.F, P), e2 = enclosure(C2, cage.F, P2);
  EXPECT_EQ(e.outside, e2.outside);
  EXPECT_NEAR(e.worst_distance, e2.worst_distance, 1e-9);
}

TEST(Enclosure, CountsAndDistancesAgainstABoxExactly) {
  // A box of half-widths h: a point is outside iff some |p_i| > h_i, and its
  // distance to the box is ||max(|p| - h, 0)||.
  const Eigen::Array3d h(1.0, 0.6, 0.8);
  const Mesh cage = test::box(h(0), h(1), h(2), 2, 3, 2);
  const Eigen::MatrixXd P = test::random_points(3000, -1.4, 1.4, 11);
  Index expected_outside = 0;
  double expected_worst = 0.0;
  for (Index i = 0; i < P.rows(); ++i) {
    const Eigen::Array3d excess = (P.row(i).transpose().array().abs() - h).max(0.0);
    if ((excess > 0).any()) {
      ++expected_outside;
      expected_worst = std::max(expected_worst, excess.matrix().norm());
    }
  }
  ASSERT_GT(expected_outside, 0);
  const EnclosureResult e = enclosure(cage.V, cage.F, P);
  EXPECT_EQ(e.outside, expected_outside);
  EXPECT_NEAR(e.worst_distance, expected_worst, 1e-12);
  EXPECT_NEAR(e.worst_distance_fraction, expected_worst / bounding_box_diagonal(P), 1e-12);
  ASSERT_GE(e.worst_point, 0);
  EXPECT_LE(e.winding(e.worst_point), 0.5);
  // Inside points: the distance to the surface is the smallest slack.
  const Eigen::MatrixXd in = test::random_points_in_ball(200, 0.5, 12);
  const Eigen::VectorXd d = distance_to_surface(cage.V, cage.F, in);
  for (Index i = 0; i < in.rows(); ++i)
    EXPECT_NEAR(d(i), (h - in.row(i).transpose().array().abs()).minCoeff(), 1e-12);
  EXPECT_TRUE(enclosure(cage.V, cage.F, in).encloses());
}

TEST(Enclosure, ScaledCageLeavesPointsOutside) {
  const Mesh cube = test::cube();
  const Eigen::MatrixXd P = test::random_points(2000, -0.95, 0.95, 13);
  EXPECT_EQ(enclosure(cube.V, cube.F, P).outside, 0);
  const Eigen::MatrixXd small = 0.8 * cube.V;
  const EnclosureResult e = enclosure(small, cube.F, P);
  EXPECT_GT(e.outside, 0);
  EXPECT_GT(e.worst_distance, 0.0);
  EXPECT_LE(e.worst_distance, std::sqrt(3.0) * (0.95 - 0.8) + 1e-12);
  // Far away: every point is out, by at least the gap.
  const Eigen::MatrixXd far = cube.V.rowwise() + Eigen::RowVector3d(100, 0, 0);
  const EnclosureResult f = enclosure(far, cube.F, P);
  EXPECT_EQ(f.outside, P.rows());
  EXPECT_GT(f.worst_distance, 98.0);
}

TEST(Enclosure, PerFrameOfAnAnimation) {
  const Mesh cage = test::icosphere(1);
  const Eigen::MatrixXd P = test::random_points_in_ball(300, 0.7, 14);
  const Index T = 4;
  Eigen::MatrixXd cages(cage.V.rows(), 3 * T), X(P.rows(), 3 * T);
  for (Index t = 0; t < T; ++t) {
    const Eigen::RowVector3d shift(0.1 * static_cast<double>(t), 0, 0);  // the cage drifts away
    cages.middleCols(3 * t, 3) = cage.V.rowwise() + shift;
    X.middleCols(3 * t, 3) = P;
  }
  const SequenceEnclosure s = enclosure_sequence(cages, cage.F, X);
  EXPECT_EQ(s.outside(0), 0);
  for (Index t = 1; t < T; ++t) EXPECT_GE(s.outside(t), s.outside(t - 1));
  EXPECT_GT(s.outside(T - 1), 0);
  EXPECT_GE(s.frames_not_enclosing, 1);
  EXPECT_EQ(s.outside(T - 1), enclosure(cages.rightCols(3), cage.F, P).outside);
}

TEST(Enclosure, RejectsBadIndices) {
  const Mesh cube = test::cube();
  Eigen::MatrixXi F = cube.F;
  F(0, 0) = 99;
  EXPECT_THROW(winding_numbers(cube.V, F, Eigen::MatrixXd::Zero(1, 3)), std::exception);
}

}  // namespace
}  // namespace cager
