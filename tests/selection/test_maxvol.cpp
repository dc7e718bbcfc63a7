#include <cager/errors.hpp>
#include <cager/selection/maxvol.hpp>

#include <Eigen/LU>
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

namespace {

using cager::Index;

using cager::test::random_matrix;
using cager::test::rows_of;

double log_abs_det(const Eigen::MatrixXd& A) {
  return std::log(std::abs(Eigen::PartialPivLU<Eigen::MatrixXd>(A).determinant()));
}

TEST(MaxVol, StoppingRuleHoldsOnExit) {
  const Eigen::MatrixXd W = random_matrix(500, 20, 3);
  const double delta = 1e-2;
  const cager::MaxVolResult r = cager::maxvol(W, {.delta = delta});
  ASSERT_TRUE(r.converged);
  // Recompute B independently of the rank-one updates.
  const Eigen::MatrixXd WH = rows_of(W, r.rows);
  const Eigen::MatrixXd B = WH.transpose().partialPivLu().solve(W.transpose()).transpose();
  EXPECT_LE(B.cwiseAbs().maxCoeff(), 1.0 + delta + 1e-9);
  EXPECT_NEAR(B.cwiseAbs().maxCoeff(), r.max_abs_coefficient, 1e-8);
  // B restricted to the selection is the identity.
  EXPECT_LT((rows_of(B, r.rows) - Eigen::MatrixXd::Identity(20, 20)).cwiseAbs().maxCoeff(), 1e-9);
}

// The kept coefficients are W W_H^{-1} for the returned rows, whichever way
// MaxVol ended: all rows as candidates, candidates certified by the rank-k
// updates, or stopped by the iteration bound.
TEST(MaxVol, KeptCoefficientsAreTheCoefficientMatrix) {
  struct Case { Index n, m; Index max_iterations; };
  for (const Case c : {Case{60, 12, 0}, Case{3000, 25, 0}, Case{3000, 25, 3}}) {
    const Eigen::MatrixXd W = random_matrix(c.n, c.m, 11);
    const cager::MaxVolResult r =
        cager::maxvol(W, {.max_iterations = c.max_iterations, .keep_coefficients = true});
    ASSERT_EQ(r.coefficients.rows(), c.n);
    ASSERT_EQ(r.coefficients.cols(), c.m);
    const Eigen::MatrixXd B =
        rows_of(W, r.rows).transpose().partialPivLu().solve(W.transpose()).transpose();
    EXPECT_LT((r.coefficients - B).cwiseAbs().maxCoeff(), 1e-9) << c.n << " by " << c.m;
  }
  EXPECT_EQ(cager::maxvol(random_matrix(60, 12, 11)).coefficients.size(), 0);
}

TEST(MaxVol, VolumeNeverDecreasesAndIsTrackedExactly) {
  const Eigen::MatrixXd W = random_matrix(300, 15, 5);
  const cager::MaxVolResult r = cager::maxvol(W, {.delta = 0.0});
  ASSERT_EQ(r.log_volume_history.size(), static_cast<std::size_t>(r.iterations + 1));
  for (std::size_t k = 1; k < r.log_volume_history.size(); ++k)
    EXPECT_GT(r.log_volume_history[k], r.log_volume_history[k - 1]);
  EXPECT_GE(r.log_volume_final, r.log_volume_initial);
  EXPECT_NEAR(r.log_volume_final, log_abs_det(rows_of(W, r.rows)), 1e-8);
  EXPECT_NEAR(r.log_volume_initial, log_abs_det(rows_of(W, r.initial_rows)), 1e-8);
  // Full-W pivots are a valid start too: nonsingular.
  EXPECT_TRUE(std::isfinite(log_abs_det(rows_of(W, cager::lu_pivot_rows(W)))));
}

TEST(MaxVol, SelectsDistinctRows) {
  const Eigen::MatrixXd W = random_matrix(200, 30, 11);
  const cager::MaxVolResult r = cager::maxvol(W);
  std::set<int> s(r.rows.data(), r.rows.data() + r.rows.size());
  EXPECT_EQ(s.size(), 30u);
  EXPECT_GE(*s.begin(), 0);
  EXPECT_LT(*s.rbegin(), 200);
}

TEST(MaxVol, ResultIsDominantAgainstEverySingleSwap) {
  // With delta = 0, no single-row exchange can increase |det| (brute force).
  const Eigen::MatrixXd W = random_matrix(12, 4, 17);
  const cager::MaxVolResult r = cager::maxvol(W, {.delta = 0.0});
  const double best = log_abs_det(rows_of(W, r.rows));
  for (Index j = 0; j < 4; ++j)
    for (Index i = 0; i < 12; ++i) {
      Eigen::VectorXi rows = r.rows;
      if ((rows.array() == static_cast<int>(i)).any()) continue;
      rows(j) = static_cast<int>(i);
      EXPECT_LE(log_abs_det(rows_of(W, rows)), best + 1e-10);
    }
}

TEST(MaxVol, FindsTheObviousSubmatrix) {
  // Rows 0..m-1 of a scaled identity dominate every other row.
  Eigen::MatrixXd W = 0.1 * random_matrix(50, 5, 2);
  W.bottomRows(5) = 10.0 * Eigen::MatrixXd::Identity(5, 5);
  const cager::MaxVolResult r = cager::maxvol(W);
  std::set<int> s(r.rows.data(), r.rows.data() + r.rows.size());
  EXPECT_EQ(s, (std::set<int>{45, 46, 47, 48, 49}));
}

TEST(MaxVol, IterationBoundIsReportedNotThrown) {
  // Start from a deliberately poor matrix so that swaps are needed.
  Eigen::MatrixXd W = random_matrix(400, 25, 23);
  const cager::MaxVolResult full = cager::maxvol(W, {.delta = 0.0});
  ASSERT_GT(full.iterations, 1);
  const cager::MaxVolResult r = cager::maxvol(W, {.delta = 0.0, .max_iterations = 1});
  EXPECT_EQ(r.iterations, 1);
  EXPECT_FALSE(r.converged);
}

TEST(MaxVol, RejectsBadInput) {
  EXPECT_THROW(cager::maxvol(random_matrix(3, 5, 1)), cager::InvalidInputError);
  Eigen::MatrixXd W = random_matrix(20, 4, 1);
  W(3, 2) = std::nan("");
  EXPECT_THROW(cager::maxvol(W), cager::InvalidInputError);
  Eigen::MatrixXd deficient = random_matrix(20, 4, 1);
  deficient.col(3) = deficient.col(0) + deficient.col(1);
  EXPECT_THROW(cager::maxvol(deficient), cager::SolverError);
}

TEST(MaxVol, DeterministicAcrossRuns) {
  const Eigen::MatrixXd W = random_matrix(1000, 40, 29);
  const auto a = cager::maxvol(W), b = cager::maxvol(W);
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.iterations, b.iterations);
}

}  // namespace

namespace {

TEST(MaxVol, ColumnsSharingTheirStrongestRowsStillGetATallStart) {
  // Every column's largest entries sit in the same few rows, so the
  // per-column candidates overlap: the start must still be a tall matrix.
  Eigen::MatrixXd W = random_matrix(2000, 12, 31);
  W.topRows(5).array() += 50.0;
  const cager::MaxVolResult r = cager::maxvol(W);
  ASSERT_TRUE(r.converged);
  const Eigen::MatrixXd B = rows_of(W, r.rows).transpose().partialPivLu().solve(W.transpose()).transpose();
  EXPECT_LE(B.cwiseAbs().maxCoeff(), 1.0 + cager::MaxVolOptions{}.delta + 1e-9);
}

}  // namespace

#include <cager/coordinates/mvc.hpp>

#include <omp.h>

#include <cstring>

namespace {

// A tall W (more than 8 rows per column) from cage coordinates: the start is
// the pivoted LU over every row, the swaps run on candidate rows, and the
// rule must still hold on every row of W.
TEST(MaxVol, TallCageCoordinatesObeyTheRuleOnEveryRow) {
  const cager::Mesh cage = cager::test::icosphere(1);  // 42 vertices
  const Eigen::MatrixXd P = cager::test::random_points_in_ball(6000, 0.9, 7);
  const Eigen::MatrixXd W = cager::mean_value_coordinates(cage.V, cage.F, P);
  ASSERT_GT(W.rows(), 8 * W.cols());
  const double delta = 1e-3;
  const cager::MaxVolResult r = cager::maxvol(W, {.delta = delta, .keep_coefficients = true});
  ASSERT_TRUE(r.converged);
  const Eigen::MatrixXd B = rows_of(W, r.rows).transpose().partialPivLu().solve(W.transpose()).transpose();
  EXPECT_LE(B.cwiseAbs().maxCoeff(), 1.0 + delta + 1e-9);
  EXPECT_NEAR(B.cwiseAbs().maxCoeff(), r.max_abs_coefficient, 1e-9);
  EXPECT_LT((r.coefficients - B).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(r.initial_rows, cager::lu_pivot_rows(W));  // the start: pivots over all rows
  for (std::size_t k = 1; k < r.log_volume_history.size(); ++k)
    EXPECT_GT(r.log_volume_history[k], r.log_volume_history[k - 1]);
  EXPECT_NEAR(r.log_volume_final, log_abs_det(rows_of(W, r.rows)), 1e-8);
}

TEST(MaxVol, TallSelectionDoesNotDependOnTheThreadCount) {
  const Eigen::MatrixXd W = random_matrix(5000, 40, 41);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const cager::MaxVolResult one = cager::maxvol(W, {.keep_coefficients = true});
  omp_set_num_threads(3);
  const cager::MaxVolResult three = cager::maxvol(W, {.keep_coefficients = true});
  omp_set_num_threads(threads);
  EXPECT_GT(one.iterations, 0);
  EXPECT_EQ(one.rows, three.rows);
  EXPECT_EQ(one.iterations, three.iterations);
  ASSERT_EQ(one.coefficients.size(), three.coefficients.size());
  EXPECT_EQ(std::memcmp(one.coefficients.data(), three.coefficients.data(),
                        sizeof(double) * static_cast<std::size_t>(one.coefficients.size())),
            0);
}

// The blocked (recursive) LU picks the pivots of plain partial pivoting:
// on a square matrix, those of Eigen's PartialPivLU.
TEST(MaxVol, LuPivotsAreThoseOfPartialPivoting) {
  const Eigen::MatrixXd A = random_matrix(150, 150, 43);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(A);
  const Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> to_original = lu.permutationP().transpose();
  const Eigen::VectorXi expected = to_original.indices();
  EXPECT_EQ(cager::lu_pivot_rows(A), expected);
}

}  // namespace
