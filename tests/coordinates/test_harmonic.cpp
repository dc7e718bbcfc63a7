// Property tests of harmonic coordinates on a grid (Joshi et al. 2007):
// partition of unity, non-negativity, interpolation of the hat functions on
// the cage, linear precision that is exact away from the surface and converges
// near it as the resolution grows, the documented exterior values, the
// diagnostics, input rejection and determinism.

#include <cager/coordinates/harmonic.hpp>
#include <cager/errors.hpp>

#include "support/shapes.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <random>
#include <vector>

namespace cager {
namespace {

double diagonal(const Eigen::MatrixXd& C) {
  return (C.colwise().maxCoeff() - C.colwise().minCoeff()).norm();
}

double sum_error(const Eigen::MatrixXd& W) {
  return (W.rowwise().sum().array() - 1.0).abs().maxCoeff();
}

// Per-point |W C - P| relative to the cage diagonal.
Eigen::VectorXd linear_errors(const Eigen::MatrixXd& W, const Mesh& cage,
                              const Eigen::MatrixXd& P) {
  return (W * cage.V - P).rowwise().norm() / diagonal(cage.V);
}

// A non-convex, star-shaped cage: an icosphere with radial bumps.
Mesh bumpy_sphere() {
  Mesh m = test::icosphere(2);
  for (Index i = 0; i < m.V.rows(); ++i) {
    const Eigen::Vector3d p = m.V.row(i);
    m.V.row(i) *= 1.0 + 0.3 * std::sin(3.0 * p.x()) * std::cos(2.0 * p.y());
  }
  return m;
}

// Random points on the faces of the cage, with the hat functions there (#P by #V).
struct SurfacePoints {
  Eigen::MatrixXd P;
  Eigen::MatrixXd hats;
};

SurfacePoints surface_points(const Mesh& cage, Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<Index> face(0, cage.F.rows() - 1);
  SurfacePoints s{Eigen::MatrixXd(n, 3), Eigen::MatrixXd::Zero(n, cage.V.rows())};
  for (Index i = 0; i < n; ++i) {
    double a = u(rng), b = u(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const double g[3] = {1 - a - b, a, b};
    const Index f = face(rng);
    s.P.row(i).setZero();
    for (int l = 0; l < 3; ++l) {
      s.P.row(i) += g[l] * cage.V.row(cage.F(f, l));
      s.hats(i, cage.F(f, l)) += g[l];
    }
  }
  return s;
}

TEST(HarmonicCoordinates, PartitionOfUnityAndNonNegative) {
  for (const Mesh& cage : {test::cube(), test::icosphere(1), bumpy_sphere()}) {
    const Eigen::MatrixXd P = test::random_points_in_ball(400, 0.6, 2);
    const HarmonicResult r = compute_harmonic_coordinates(cage.V, cage.F, P, {.resolution = 16});
    ASSERT_EQ(r.W.rows(), P.rows());
    ASSERT_EQ(r.W.cols(), cage.V.rows());
    ASSERT_TRUE(r.W.allFinite());
    EXPECT_LT(sum_error(r.W), 1e-10);
    EXPECT_GT(r.W.minCoeff(), -1e-10);
    EXPECT_LT(r.solver_residual, 1e-10);
  }
}

TEST(HarmonicCoordinates, LinearPrecisionIsExactInCellsAwayFromTheSurface) {
  // The scheme is exact on linear functions, so a point whose cell has all
  // eight corners inside the cage is reproduced to solver tolerance; for the
  // unit sphere, points within radius 1 - 2 sqrt(3) h qualify.
  const Mesh cage = test::icosphere(2);
  const int resolution = 16;
  const double h = 2.0 / resolution;
  const double inscribed = 0.98;  // the icosphere's faces lie within [0.98, 1] of the centre
  const Eigen::MatrixXd P =
      test::random_points_in_ball(500, inscribed - 2 * std::sqrt(3.0) * h, 4);
  const Eigen::MatrixXd W = harmonic_coordinates(cage.V, cage.F, P, {.resolution = resolution});
  EXPECT_LT(linear_errors(W, cage, P).maxCoeff(), 1e-10);
}

TEST(HarmonicCoordinates, LinearPrecisionConvergesWithResolution) {
  // Near the surface the outside corners of a cell carry the hat functions of
  // their closest cage points: an O(h) error, which must shrink as the
  // resolution grows.
  const Mesh cage = bumpy_sphere();
  const Eigen::MatrixXd P = test::random_points_in_ball(1000, 0.7, 6);
  std::vector<double> max_error, mean_error;
  for (int resolution : {8, 16, 32}) {
    const Eigen::MatrixXd W = harmonic_coordinates(cage.V, cage.F, P, {.resolution = resolution});
    const Eigen::VectorXd e = linear_errors(W, cage, P);
    max_error.push_back(e.maxCoeff());
    mean_error.push_back(e.mean());
  }
  for (std::size_t i = 1; i < max_error.size(); ++i) {
    EXPECT_LT(mean_error[i], 0.75 * mean_error[i - 1]) << "resolution step " << i;
    EXPECT_LT(max_error[i], max_error[i - 1]) << "resolution step " << i;
  }
  EXPECT_LT(max_error.back(), 0.25 * max_error.front());
  EXPECT_GT(max_error.front(), 1e-6);  // coarse grids do miss: the test can fail
}

TEST(HarmonicCoordinates, InterpolateTheHatFunctionsOnTheCage) {
  // On the surface the coordinates tend to the hat functions: the error (the
  // l1 distance of a row to the hats, at most 2) shrinks with the cell size
  // relative to the cage's edges.
  const Mesh cage = test::box(1.0, 1.0, 1.0, 2, 2, 2);
  const SurfacePoints s = surface_points(cage, 500, 3);
  double previous = 2.0;
  for (int resolution : {6, 12, 24}) {
    const Eigen::MatrixXd W =
        harmonic_coordinates(cage.V, cage.F, s.P, {.resolution = resolution});
    const double error = (W - s.hats).cwiseAbs().rowwise().sum().maxCoeff();
    EXPECT_LT(error, 0.75 * previous) << "resolution " << resolution;
    previous = error;
  }
  EXPECT_LT(previous, 0.25);  // at resolution 24
}

TEST(HarmonicCoordinates, PointsBeyondTheGridTakeTheirClosestCagePoint) {
  const Mesh cage = test::cube();
  Eigen::MatrixXd P(3, 3);
  P << 5.0, 0.2, -0.3,  // closest point (1, 0.2, -0.3) on a face
      -4.0, 0.5, 9.0,   // closest point on the edge x = -1, z = 1
      7.0, 7.0, 7.0;    // closest point: the vertex (1, 1, 1)
  Eigen::MatrixXd closest(3, 3);
  closest << 1.0, 0.2, -0.3, -1.0, 0.5, 1.0, 1.0, 1.0, 1.0;
  const Eigen::MatrixXd W = harmonic_coordinates(cage.V, cage.F, P, {.resolution = 8});
  EXPECT_LT(sum_error(W), 1e-12);
  EXPECT_GE(W.minCoeff(), 0.0);
  EXPECT_LT((W * cage.V - closest).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(HarmonicCoordinates, OutsidePointsNearTheCageStillSumToOne) {
  const Mesh cage = test::icosphere(2);
  Eigen::MatrixXd P = test::random_points_in_ball(200, 1.0, 12);
  for (Index i = 0; i < P.rows(); ++i) P.row(i) = (1.02 + 0.05 * P.row(i).norm()) * P.row(i).normalized();
  const Eigen::MatrixXd W = harmonic_coordinates(cage.V, cage.F, P, {.resolution = 16});
  EXPECT_LT(sum_error(W), 1e-10);
  EXPECT_GT(W.minCoeff(), -1e-10);
}

TEST(HarmonicCoordinates, DiagnosticsDescribeTheGrid) {
  // Box [-2,2]x[-1,1]x[-0.5,0.5] at resolution 21: h = 4/21, and the centred
  // grid puts no node on a face, so the nodes inside can be counted by hand.
  const Mesh cage = test::box(2.0, 1.0, 0.5, 2, 1, 1);
  const Eigen::MatrixXd P = test::random_points(50, -0.4, 0.4, 1);
  const HarmonicResult r = compute_harmonic_coordinates(cage.V, cage.F, P, {.resolution = 21});
  EXPECT_DOUBLE_EQ(r.cell_size, 4.0 / 21);
  // Cells: ceil(side / h) + 3 (the margin), centred on the box; nodes one more.
  EXPECT_EQ(r.grid_size, Eigen::Vector3i(25, 15, 10));
  // The same grid from the cage's box alone, before any work (as decoders bound it).
  EXPECT_EQ(harmonic_grid_size(cage.V, 21), r.grid_size);
  EXPECT_EQ(harmonic_grid_size(cage.V, 4096), Eigen::Vector3i(4100, 2052, 1028));
  EXPECT_THROW(harmonic_grid_size(cage.V, 3), InvalidInputError);
  EXPECT_THROW(harmonic_grid_size(cage.V, 4097), InvalidInputError);
  // Nodes at (i - 12) h along x, faces at +-10.5 h: 21 nodes inside; along y,
  // (j - 7) h against +-5.25 h: 11; along z, (k - 4.5) h against +-2.625 h: 6.
  EXPECT_EQ(r.interior_nodes, 21 * 11 * 6);
  // Every node next to a face has one cut edge toward it.
  EXPECT_EQ(r.boundary_crossings, 2 * (11 * 6 + 21 * 6 + 21 * 11));
  EXPECT_LT(r.solver_residual, 1e-10);
  for (double ms : {r.setup_ms, r.factorisation_ms, r.solve_ms, r.interpolation_ms})
    EXPECT_GE(ms, 0.0);
}

TEST(HarmonicCoordinates, SmallBlocksGiveTheSameWeights) {
  const Mesh cage = test::icosphere(1);
  const Eigen::MatrixXd P = test::random_points_in_ball(100, 0.8, 7);
  const Eigen::MatrixXd W1 = harmonic_coordinates(cage.V, cage.F, P, {.resolution = 12});
  const Eigen::MatrixXd W2 =
      harmonic_coordinates(cage.V, cage.F, P, {.resolution = 12, .block_size = 5});
  EXPECT_LT((W1 - W2).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(HarmonicCoordinates, RejectBadInput) {
  const Mesh cage = test::cube();
  const Eigen::MatrixXd P = Eigen::MatrixXd::Zero(2, 3);
  EXPECT_THROW(harmonic_coordinates(cage.V, cage.F, P, {.resolution = 3}), InvalidInputError);
  EXPECT_THROW(harmonic_coordinates(cage.V, cage.F, P, {.block_size = 0}), InvalidInputError);
  EXPECT_THROW(harmonic_coordinates(cage.V.leftCols(2), cage.F, P), InvalidInputError);
  EXPECT_THROW(harmonic_coordinates(cage.V, cage.F, Eigen::MatrixXd::Zero(1, 2)),
               InvalidInputError);
  Eigen::MatrixXi bad = cage.F;
  bad(3, 2) = -1;
  EXPECT_THROW(harmonic_coordinates(cage.V, bad, P), InvalidInputError);
  Eigen::MatrixXd nan_points = P;
  nan_points(0, 0) = std::nan("");
  EXPECT_THROW(harmonic_coordinates(cage.V, cage.F, nan_points), InvalidInputError);
}

TEST(HarmonicCoordinates, ProgressCanCancel) {
  const Mesh cage = test::cube();
  HarmonicOptions options{.resolution = 8};
  options.progress = [](std::string_view, double) { return false; };
  EXPECT_THROW(harmonic_coordinates(cage.V, cage.F, Eigen::MatrixXd::Zero(1, 3), options),
               Cancelled);
}

TEST(HarmonicCoordinates, DeterministicAcrossThreadCounts) {
  const Mesh cage = bumpy_sphere();
  Eigen::MatrixXd P = test::random_points_in_ball(500, 1.2, 9);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const Eigen::MatrixXd W1 = harmonic_coordinates(cage.V, cage.F, P, {.resolution = 16});
  omp_set_num_threads(std::max(2, saved));
  const Eigen::MatrixXd W2 = harmonic_coordinates(cage.V, cage.F, P, {.resolution = 16});
  omp_set_num_threads(saved);
  EXPECT_EQ((W1 - W2).cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace cager
