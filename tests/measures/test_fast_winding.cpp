#include <cager/errors.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/measures/fast_winding.hpp>

#include <gtest/gtest.h>

#include <random>

#include "support/shapes.hpp"

namespace cager {
namespace {

// An icosphere with every vertex jittered and one vertex pushed through the
// far side (a fold: the region beyond has w = -1), and test points that
// include points on its axis beyond the far side.
struct FoldedCage {
  Mesh cage;
  Eigen::MatrixXd points;
};

FoldedCage folded_cage(unsigned seed) {
  FoldedCage s{test::icosphere(2), {}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Index i = 0; i < s.cage.V.rows(); ++i)
    s.cage.V.row(i) *= 1.0 + 0.1 * u(rng);
  const Index v = static_cast<Index>(seed) % s.cage.V.rows();
  const Eigen::RowVector3d axis = s.cage.V.row(v).normalized();
  s.cage.V.row(v) = -1.8 * axis;
  const Eigen::MatrixXd random = test::random_points(3000, -1.6, 1.6, seed);
  s.points.resize(random.rows() + 3, 3);
  s.points << random, -1.3 * axis, -1.5 * axis, 0.5 * axis;
  return s;
}

TEST(FastWinding, EqualsExactOnRandomFoldedCages) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const FoldedCage s = folded_cage(seed);
    const FastWindingResult fast = fast_winding_numbers(s.cage.V, s.cage.F, s.points);
    const Eigen::VectorXd exact = winding_numbers(s.cage.V, s.cage.F, s.points);
    ASSERT_TRUE(fast.closed);
    EXPECT_LT((fast.winding - exact).cwiseAbs().maxCoeff(), 1e-9) << "seed " << seed;
    // The fold is there: the points on the axis beyond the far side are inverted.
    const Index n = s.points.rows();
    EXPECT_NEAR(fast.winding(n - 2), -1.0, 1e-12) << "seed " << seed;
    EXPECT_LT(fast.exact_evaluations, n / 10) << "seed " << seed;
    for (Index i = 0; i < n; ++i) {  // the classification is the exact one
      EXPECT_EQ(fast.winding(i) <= 0.5, exact(i) <= 0.5);
      EXPECT_EQ(fast.winding(i) >= 1.5, exact(i) >= 1.5);
      EXPECT_EQ(fast.winding(i) <= -0.5, exact(i) <= -0.5);
    }
  }
}

// A tangle: every vertex of a closed sphere thrown anywhere in a box, so that
// most faces cross most others and each grid cell holds most of the faces
// (the case of a blown-up cage animation). The crossing count must still be
// the exact winding number, whatever the order of the points.
TEST(FastWinding, EqualsExactOnATangleInAnyPointOrder) {
  for (unsigned seed = 1; seed <= 3; ++seed) {
    Mesh cage = test::icosphere(2);
    cage.V = test::random_points(cage.V.rows(), -1.0, 1.0, 100 + seed);
    const Eigen::MatrixXd points = test::random_points(4000, -1.2, 1.2, seed);
    const FastWindingResult fast = fast_winding_numbers(cage.V, cage.F, points);
    const Eigen::VectorXd exact = winding_numbers(cage.V, cage.F, points);
    ASSERT_TRUE(fast.closed);
    EXPECT_LT((fast.winding - exact).cwiseAbs().maxCoeff(), 1e-9) << "seed " << seed;
    EXPECT_GE(fast.winding.maxCoeff() - fast.winding.minCoeff(), 4.0) << "seed " << seed << ": not a tangle";
    // The same values, bit for bit, for the points reversed.
    const Eigen::MatrixXd reversed = points.colwise().reverse();
    const FastWindingResult back = fast_winding_numbers(cage.V, cage.F, reversed);
    for (Index i = 0; i < points.rows(); ++i)
      ASSERT_EQ(back.winding(points.rows() - 1 - i), fast.winding(i)) << "seed " << seed << ", point " << i;
  }
}

TEST(FastWinding, RaysThroughVerticesAndEdgesAreEvaluatedExactly) {
  const Mesh cage = test::box(1.0, 0.6, 0.8, 3, 2, 2);
  // Points sharing (y, z) with a vertex or an edge midpoint: their +x ray
  // grazes the surface, where the crossing count is not certified.
  Eigen::MatrixXd P(2 * cage.F.rows(), 3);
  for (Index f = 0; f < cage.F.rows(); ++f) {
    P.row(2 * f) = cage.V.row(cage.F(f, 0));
    P.row(2 * f + 1) = 0.5 * (cage.V.row(cage.F(f, 1)) + cage.V.row(cage.F(f, 2)));
    P(2 * f, 0) = P(2 * f + 1, 0) = -0.25;  // move along the ray's axis: inside or outside
  }
  const FastWindingResult fast = fast_winding_numbers(cage.V, cage.F, P);
  EXPECT_GT(fast.exact_evaluations, 0);
  const Eigen::VectorXd exact = winding_numbers(cage.V, cage.F, P);
  EXPECT_LT((fast.winding - exact).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(FastWinding, OneInsideZeroOutsideHalfOnTheSurface) {
  const Mesh cube = test::cube();
  const Eigen::MatrixXd in = test::random_points(1000, -0.99, 0.99, 3);
  EXPECT_EQ(fast_winding_numbers(cube.V, cube.F, in).winding, Eigen::VectorXd::Ones(1000));
  const Eigen::MatrixXd far = test::random_points(1000, 1.01, 3.0, 4);
  EXPECT_EQ(fast_winding_numbers(cube.V, cube.F, far).winding, Eigen::VectorXd::Zero(1000));
  Eigen::MatrixXd on(cube.F.rows(), 3);
  for (Index f = 0; f < cube.F.rows(); ++f)
    on.row(f) = 0.2 * cube.V.row(cube.F(f, 0)) + 0.3 * cube.V.row(cube.F(f, 1)) + 0.5 * cube.V.row(cube.F(f, 2));
  const FastWindingResult r = fast_winding_numbers(cube.V, cube.F, on);
  EXPECT_LT((r.winding.array() - 0.5).abs().maxCoeff(), 1e-10);
  EXPECT_EQ(r.exact_evaluations, cube.F.rows());
}

TEST(FastWinding, OpenOrMisorientedMeshesAreEvaluatedExactly) {
  const Mesh sphere = test::icosphere(1);
  EXPECT_TRUE(is_closed_oriented(sphere.F));
  const Eigen::MatrixXi open = sphere.F.topRows(sphere.F.rows() - 1);
  Eigen::MatrixXi flipped = sphere.F;
  std::swap(flipped(0, 1), flipped(0, 2));
  EXPECT_FALSE(is_closed_oriented(open));
  EXPECT_FALSE(is_closed_oriented(flipped));
  const Eigen::MatrixXd P = test::random_points(300, -1.2, 1.2, 5);
  const FastWindingResult r = fast_winding_numbers(sphere.V, open, P);
  EXPECT_FALSE(r.closed);
  EXPECT_EQ(r.exact_evaluations, P.rows());
  EXPECT_EQ(r.winding, winding_numbers(sphere.V, open, P));
}

TEST(FastWinding, RejectsBadInput) {
  const Mesh cube = test::cube();
  Eigen::MatrixXi F = cube.F;
  F(0, 0) = 99;
  EXPECT_THROW(fast_winding_numbers(cube.V, F, Eigen::MatrixXd::Zero(1, 3)), InvalidInputError);
  EXPECT_THROW(fast_winding_numbers(cube.V, cube.F, Eigen::MatrixXd::Zero(1, 2)), InvalidInputError);
}

}  // namespace
}  // namespace cager
