#include <cager/errors.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/measures/validity.hpp>

#include <gtest/gtest.h>

#include <Eigen/QR>

#include <omp.h>

#include "support/shapes.hpp"

namespace cager {
namespace {

// T frames of the same points and cage layout.
Eigen::MatrixXd repeat(const Eigen::MatrixXd& A, Index T) { return A.replicate(1, T); }

TEST(Validity, ARigidlyMovedValidCageIsValidInEveryFrame) {
  const Mesh cage = test::icosphere(2);
  const Index T = 6;
  const Eigen::MatrixXd cages = test::animate_cage(cage.V, T, "rigid");
  // The points move with the cage: the same rigid motion of points in the ball.
  const Eigen::MatrixXd P = test::random_points_in_ball(2000, 0.9, 3);
  Eigen::MatrixXd Q(P.rows(), 3 * T);
  for (Index t = 0; t < T; ++t) {
    // The rigid map of frame t, recovered from four cage vertices (affine fit).
    Eigen::MatrixXd A(cage.V.rows(), 4), B = cages.middleCols(3 * t, 3);
    A << cage.V, Eigen::VectorXd::Ones(cage.V.rows());
    const Eigen::MatrixXd M = A.colPivHouseholderQr().solve(B);
    Eigen::MatrixXd Ph(P.rows(), 4);
    Ph << P, Eigen::VectorXd::Ones(P.rows());
    Q.middleCols(3 * t, 3) = Ph * M;
  }
  const ValidityResult r = cage_validity(cages, cage.F, Q);
  EXPECT_TRUE(r.valid());
  EXPECT_EQ(r.outside_max, 0);
  EXPECT_EQ(r.folded_max, 0);
  EXPECT_EQ(r.self_intersections_max, 0);
  EXPECT_NEAR(r.winding_min_all, 1.0, 1e-12);
  EXPECT_NEAR(r.winding_max_all, 1.0, 1e-12);
  EXPECT_EQ(r.outside.size(), T);
}

TEST(Validity, AFoldedCageHasSelfIntersectionsAndPointsInFolds) {
  const Mesh cage = test::icosphere(2);
  const Index T = 3;
  Eigen::MatrixXd cages = repeat(cage.V, T);
  const Eigen::RowVector3d axis = cage.V.row(5).normalized();
  cages.block(5, 3, 1, 3) = -1.8 * axis;  // frame 1: vertex 5 through the far side
  cages.block(0, 6, cage.V.rows(), 3) *= 2.0;   // frame 2: inflated, enclosing all
  Eigen::MatrixXd P(4, 3);
  P << -1.3 * axis, -1.5 * axis, 0.0, 0.0, 0.0, 0.5 * axis;
  const ValidityResult r = cage_validity(cages, cage.F, repeat(P, T));
  EXPECT_EQ(r.outside(0), 2);  // the two points beyond the sphere
  EXPECT_EQ(r.folded(0), 0);
  EXPECT_EQ(r.self_intersections(0), 0);
  // The two points beyond the far side have w = -1: outside and inverted;
  // the centre and the point towards the moved vertex's old place are swept out.
  EXPECT_EQ(r.folded(1), 2);
  EXPECT_EQ(r.inverted(1), 2);
  EXPECT_EQ(r.covered_twice(1), 0);
  EXPECT_EQ(r.outside(1), 4);
  EXPECT_NEAR(r.winding_min(1), -1.0, 1e-12);
  EXPECT_GT(r.self_intersections(1), 0);
  EXPECT_EQ(r.self_intersections(1), self_intersections(cages.middleCols(3, 3), cage.F).pairs.rows());
  EXPECT_EQ(r.self_intersections(2), 0);
  EXPECT_EQ(r.outside(2), 0);
  EXPECT_EQ(r.frames_invalid, 2);
  EXPECT_EQ(r.outside_max, 4);
  EXPECT_DOUBLE_EQ(r.outside_mean, 2.0);
  EXPECT_NEAR(r.winding_min_all, -1.0, 1e-12);
}

TEST(Validity, CrossingPairsAreLocalFoldsOrDistantPartsMeeting) {
  // A tall box (1 by 1 by 8, 8 segments in z): frame 0 as built; frame 1 one
  // side vertex pushed across to beyond the opposite edge (a local fold: every
  // crossing pair within a few face rings); frame 2 the top half moved down
  // past the bottom (the top cap through the bottom cap, 8 rings and more
  // apart, besides the folds where the sides pass each other).
  const Mesh cage = test::box(0.5, 0.5, 4.0, 1, 1, 8);
  const Index T = 3;
  Eigen::MatrixXd cages = repeat(cage.V, T);
  Index side = -1;
  for (Index v = 0; v < cage.V.rows(); ++v)
    if (std::abs(cage.V(v, 2)) < 1e-9 && cage.V(v, 0) > 0.4 && cage.V(v, 1) > 0.4) side = v;
  ASSERT_GE(side, 0);
  cages.block(side, 3, 1, 2) = Eigen::RowVector2d(-0.8, -0.8);  // through the opposite sides
  for (Index v = 0; v < cage.V.rows(); ++v)
    if (cage.V(v, 2) > 0.1) cages(v, 6 + 2) -= 6.0;  // z from (0, 4] to (-6, -2]
  const Eigen::MatrixXd P = Eigen::MatrixXd::Zero(1, 3);
  const ValidityResult r = cage_validity(cages, cage.F, repeat(P, T));
  EXPECT_EQ(r.self_intersections(0), 0);
  EXPECT_EQ(r.local_intersections(0), 0);
  ASSERT_GT(r.self_intersections(1), 0);
  EXPECT_EQ(r.local_intersections(1), r.self_intersections(1)) << "a vertex pushed through its neighbours is a local fold";
  ASSERT_GT(r.self_intersections(2), 0);
  EXPECT_LT(r.local_intersections(2), r.self_intersections(2)) << "the caps, far apart, meet";
  EXPECT_EQ(r.local_intersections_max, std::max(r.local_intersections(1), r.local_intersections(2)));
  EXPECT_EQ(r.distant_intersections_max, r.self_intersections(2) - r.local_intersections(2));
  // With no ring called local every pair is distant; with rings enough to
  // reach across the whole box every pair is local.
  ValidityOptions none;
  none.local_rings = 0;
  const ValidityResult all_distant = cage_validity(cages, cage.F, repeat(P, T), none);
  EXPECT_EQ(all_distant.local_intersections_max, 0);
  EXPECT_EQ(all_distant.distant_intersections_max, r.self_intersections_max);
  ValidityOptions wide;
  wide.local_rings = 100;
  EXPECT_EQ(cage_validity(cages, cage.F, repeat(P, T), wide).distant_intersections_max, 0);
  // Appending frames keeps the classification.
  ValidityResult first = cage_validity(cages.leftCols(3), cage.F, P);
  append_validity(first, cage_validity(cages.rightCols(6), cage.F, repeat(P, 2)));
  EXPECT_EQ(first.local_intersections, r.local_intersections);
  EXPECT_EQ(first.distant_intersections_max, r.distant_intersections_max);
}

TEST(Validity, CoveredTwiceCountsAsFolded) {
  // Two copies of a cube, overlapping: the common part is covered twice.
  const Mesh cube = test::cube();
  Eigen::MatrixXd V(16, 3);
  V << cube.V, cube.V.rowwise() + Eigen::RowVector3d(1, 0, 0);
  Eigen::MatrixXi F(24, 3);
  F << cube.F, cube.F.array() + 8;
  Eigen::MatrixXd P(3, 3);
  P << 0.5, 0.1, 0.2, -0.5, 0.1, 0.2, 3, 0, 0;
  const ValidityResult r = cage_validity(V, F, P);
  EXPECT_EQ(r.folded(0), 1);
  EXPECT_EQ(r.covered_twice(0), 1);
  EXPECT_EQ(r.inverted(0), 0);
  EXPECT_EQ(r.outside(0), 1);
  EXPECT_NEAR(r.winding_max(0), 2.0, 1e-12);
  EXPECT_GT(r.self_intersections(0), 0);
}

TEST(Validity, OutsideCountsAgreeWithTheExactEnclosure) {
  const Mesh cage = test::box(1.0, 0.6, 0.8, 3, 2, 2);
  const Index T = 5;
  const Eigen::MatrixXd cages = test::animate_cage(cage.V, T, "twist");
  const Eigen::MatrixXd X = repeat(test::random_points(3000, -1.1, 1.1, 21), T);
  const ValidityResult r = cage_validity(cages, cage.F, X);
  const SequenceEnclosure e = enclosure_sequence(cages, cage.F, X, {.distances = false});
  EXPECT_EQ(r.outside, e.outside);
  EXPECT_GT(r.outside.minCoeff(), 0);
}

TEST(Validity, FindsTheWorstPointError) {
  const Mesh cage = test::icosphere(1);
  const Index T = 4;
  const Eigen::MatrixXd X = repeat(test::random_points_in_ball(500, 0.8, 4), T);
  Eigen::MatrixXd Q = X;
  Q.middleCols(3, 3).array() += 1e-3;  // a small error everywhere in frame 1
  Q(17, 3 * 2 + 1) += 0.25;           // the worst: point 17 of frame 2
  const ValidityResult r = cage_validity(repeat(cage.V, T), cage.F, Q, X);
  EXPECT_EQ(r.worst_error_point, 17);
  EXPECT_EQ(r.worst_error_frame, 2);
  EXPECT_DOUBLE_EQ(r.worst_error, 0.25);
  EXPECT_NEAR(r.error_max(1), std::sqrt(3.0) * 1e-3, 1e-12);
  EXPECT_EQ(r.error_max(0), 0.0);
  EXPECT_GT(r.worst_error_fraction, 0.0);
}

TEST(Validity, DeterministicWhateverTheThreadCount) {
  const Mesh cage = test::icosphere(2);
  const Index T = 8;
  Eigen::MatrixXd cages = test::animate_cage(cage.V, T, "bend");
  cages.block(3, 9, 1, 3) *= -1.6;  // a fold in frame 3
  const Eigen::MatrixXd X = repeat(test::random_points(2000, -1.3, 1.3, 8), T);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const ValidityResult one = cage_validity(cages, cage.F, X, X);
  omp_set_num_threads(4);
  const ValidityResult four = cage_validity(cages, cage.F, X, X);
  omp_set_num_threads(threads);
  EXPECT_EQ(one.outside, four.outside);
  EXPECT_EQ(one.folded, four.folded);
  EXPECT_EQ(one.self_intersections, four.self_intersections);
  EXPECT_EQ(one.winding_min, four.winding_min);
  EXPECT_GT(one.self_intersections(3), 0);
}

TEST(Validity, RejectsMismatchedShapes) {
  const Mesh cage = test::cube();
  const Eigen::MatrixXd X = Eigen::MatrixXd::Zero(5, 6);
  EXPECT_THROW(cage_validity(cage.V, cage.F, X), InvalidInputError);
  EXPECT_THROW(cage_validity(repeat(cage.V, 2), cage.F, X, Eigen::MatrixXd::Zero(5, 3)), InvalidInputError);
  Eigen::MatrixXi F = cage.F;
  F(0, 0) = 8;
  EXPECT_THROW(cage_validity(repeat(cage.V, 2), F, X), InvalidInputError);
}

}  // namespace
}  // namespace cager
