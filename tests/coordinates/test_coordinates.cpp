// Tests of the coordinate-system dispatch: names, unknown counts, reference
// unknowns, that each system reproduces the reference points through
// cage_unknowns, and that a sequence made from known cages through Green
// coordinates is recovered exactly by MaxVol inversion.

#include <cager/coordinates/coordinates.hpp>
#include <cager/coordinates/green.hpp>
#include <cager/coordinates/harmonic.hpp>
#include <cager/coordinates/mvc.hpp>
#include <cager/errors.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/selection/maxvol.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace cager {
namespace {

CoordinatesOptions at_resolution(CoordinateSystem system, int resolution) {
  CoordinatesOptions o;
  o.system = system;
  o.harmonic.resolution = resolution;
  return o;
}

constexpr CoordinateSystem kSystems[] = {CoordinateSystem::mvc, CoordinateSystem::green,
                                         CoordinateSystem::harmonic};

TEST(Coordinates, NamesRoundTrip) {
  for (CoordinateSystem s : kSystems) EXPECT_EQ(parse_coordinate_system(to_string(s)), s);
  EXPECT_EQ(to_string(CoordinateSystem::green), "green");
  EXPECT_THROW(parse_coordinate_system("gc"), InvalidInputError);
  EXPECT_THROW(parse_coordinate_system(""), InvalidInputError);
  EXPECT_THROW(parse_coordinate_system("MVC"), InvalidInputError);
}

TEST(Coordinates, UnknownCounts) {
  EXPECT_EQ(unknown_count(CoordinateSystem::mvc, 351, 698), 351);
  EXPECT_EQ(unknown_count(CoordinateSystem::harmonic, 351, 698), 351);
  EXPECT_EQ(unknown_count(CoordinateSystem::green, 351, 698), 351 + 698);
  EXPECT_THROW(unknown_count(CoordinateSystem::green, -1, 4), InvalidInputError);
}

TEST(Coordinates, ReferenceUnknowns) {
  const Mesh cage = test::icosphere(1);
  for (CoordinateSystem s : {CoordinateSystem::mvc, CoordinateSystem::harmonic})
    EXPECT_EQ(cage_unknowns(s, cage.V, cage.F), cage.V);
  const Eigen::MatrixXd U = cage_unknowns(CoordinateSystem::green, cage.V, cage.F);
  ASSERT_EQ(U.rows(), unknown_count(CoordinateSystem::green, cage.V.rows(), cage.F.rows()));
  EXPECT_EQ(U.topRows(cage.V.rows()), cage.V);
  const Eigen::MatrixXd N = U.bottomRows(cage.F.rows());
  for (Index j = 0; j < N.rows(); ++j) {
    EXPECT_NEAR(N.row(j).norm(), 1.0, 1e-14);
    // On the unit icosphere the outward normal points away from the origin.
    const Eigen::RowVector3d centroid =
        (cage.V.row(cage.F(j, 0)) + cage.V.row(cage.F(j, 1)) + cage.V.row(cage.F(j, 2))) / 3.0;
    EXPECT_GT(N.row(j).dot(centroid.normalized()), 0.9);
  }
}

TEST(Coordinates, DispatchMatchesEachSystem) {
  const Mesh cage = test::icosphere(1);
  const Eigen::MatrixXd P = test::random_points_in_ball(100, 0.8, 2);
  EXPECT_EQ(compute_coordinates(cage.V, cage.F, P, {.system = CoordinateSystem::mvc}),
            mean_value_coordinates(cage.V, cage.F, P));
  EXPECT_EQ(compute_coordinates(cage.V, cage.F, P, {.system = CoordinateSystem::green}),
            green_coordinates(cage.V, cage.F, P));
  // The resolution is passed through: 12 and 20 give different weights.
  const Eigen::MatrixXd H12 = compute_coordinates(
      cage.V, cage.F, P, at_resolution(CoordinateSystem::harmonic, 12));
  EXPECT_EQ(H12, harmonic_coordinates(cage.V, cage.F, P, {.resolution = 12}));
  const Eigen::MatrixXd H20 = compute_coordinates(
      cage.V, cage.F, P, at_resolution(CoordinateSystem::harmonic, 20));
  EXPECT_GT((H12 - H20).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Coordinates, EverySystemReproducesInteriorPointsThroughItsUnknowns) {
  const Mesh cage = test::icosphere(2);
  const Eigen::MatrixXd P = test::random_points_in_ball(300, 0.85, 3);
  const double diag = 2.0;
  for (CoordinateSystem s : kSystems) {
    const Eigen::MatrixXd W =
        compute_coordinates(cage.V, cage.F, P, at_resolution(s, 24));
    ASSERT_EQ(W.cols(), unknown_count(s, cage.V.rows(), cage.F.rows())) << to_string(s);
    const double error =
        (W * cage_unknowns(s, cage.V, cage.F) - P).rowwise().norm().maxCoeff() / diag;
    // Harmonic coordinates are a discretisation: close, not exact.
    EXPECT_LT(error, s == CoordinateSystem::harmonic ? 1e-2 : 1e-9) << to_string(s);
    const double sum_error =
        (W.leftCols(cage.V.rows()).rowwise().sum().array() - 1.0).abs().maxCoeff();
    EXPECT_LT(sum_error, 1e-10) << to_string(s);
  }
}

TEST(Coordinates, ProgressReachesEverySystem) {
  const Mesh cage = test::cube();
  const Eigen::MatrixXd P = test::random_points(20, -0.5, 0.5);
  for (CoordinateSystem s : kSystems) {
    int calls = 0;
    CoordinatesOptions options = at_resolution(s, 8);
    options.progress = [&](std::string_view, double) { return ++calls > 0; };
    compute_coordinates(cage.V, cage.F, P, options);
    EXPECT_GT(calls, 0) << to_string(s);
  }
}

TEST(Coordinates, GreenSequenceFromKnownCagesIsRecoveredExactly) {
  // P_t = G [C_t; N_t] for known cages C_t and face vectors N_t (the scaled
  // normals of a similarity, then free perturbations of both): MaxVol picks m
  // rows, and inverting the square W_H returns every frame's unknowns.
  const Mesh cage = test::icosphere(1);  // 42 vertices, 80 faces: m = 122
  const Index m = unknown_count(CoordinateSystem::green, cage.V.rows(), cage.F.rows());
  const Eigen::MatrixXd P_R = test::random_points_in_ball(600, 0.9, 4);
  const Eigen::MatrixXd W =
      compute_coordinates(cage.V, cage.F, P_R, {.system = CoordinateSystem::green});
  const Index frames = 5;
  const Eigen::MatrixXd cages = test::animate_cage(cage.V, frames, "twist");
  Eigen::MatrixXd unknowns(m, 3 * frames);
  for (Index t = 0; t < frames; ++t) {
    unknowns.block(0, 3 * t, cage.V.rows(), 3) = cages.middleCols(3 * t, 3);
    unknowns.block(cage.V.rows(), 3 * t, cage.F.rows(), 3) =
        unit_face_normals(cages.middleCols(3 * t, 3), cage.F) * (1.0 + 0.1 * t);
  }
  const Eigen::MatrixXd X = W * unknowns;  // the sequence, #P by 3T
  const MaxVolResult selection = maxvol(W);
  ASSERT_EQ(selection.rows.size(), m);
  const Eigen::MatrixXd W_H = W(selection.rows, Eigen::all);
  const LinearInverse inverse = precompute_inverse(W_H, RegularizationTerm{}, {});
  const Eigen::MatrixXd recovered =
      apply_inverse(inverse, X(selection.rows, Eigen::all));
  const double scale = unknowns.cwiseAbs().maxCoeff();
  EXPECT_LT((recovered - unknowns).cwiseAbs().maxCoeff() / scale, 1e-8);
  // Decoding with the same layout gives back every point of every frame.
  EXPECT_LT((W * recovered - X).cwiseAbs().maxCoeff() / scale, 1e-9);
}

}  // namespace
}  // namespace cager
