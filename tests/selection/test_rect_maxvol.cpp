#include <cager/errors.hpp>
#include <cager/pipeline.hpp>
#include <cager/selection/maxvol.hpp>
#include <cager/selection/rect_maxvol.hpp>

#include "support/shapes.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

namespace {

using cager::Index;

using cager::test::random_matrix;
using cager::test::rows_of;

/// log det(S^T S), computed directly.
double log_det_gram(const Eigen::MatrixXd& S) {
  const Eigen::LLT<Eigen::MatrixXd> llt(S.transpose() * S);
  return 2.0 * llt.matrixLLT().diagonal().array().log().sum();
}

TEST(RectMaxVol, RowsAreDistinctAndStartWithTheSquareMaxVolRows) {
  const Eigen::MatrixXd W = random_matrix(400, 20, 3);
  const cager::RectMaxVolResult r = cager::rect_maxvol(W, {.rows = 50});
  ASSERT_EQ(r.rows.size(), 50);
  EXPECT_EQ(r.added, 30);
  const std::set<int> s(r.rows.data(), r.rows.data() + r.rows.size());
  EXPECT_EQ(s.size(), 50u);
  EXPECT_GE(*s.begin(), 0);
  EXPECT_LT(*s.rbegin(), 400);
  const cager::MaxVolResult square = cager::maxvol(W);
  EXPECT_EQ(r.rows.head(20), square.rows);
  EXPECT_EQ(r.square.rows, square.rows);
}

TEST(RectMaxVol, DefaultSelectsTwiceTheColumnsAndClampsToTheRows) {
  const Eigen::MatrixXd W = random_matrix(100, 12, 4);
  EXPECT_EQ(cager::rect_maxvol(W).rows.size(), 24);
  const cager::RectMaxVolResult all = cager::rect_maxvol(W, {.rows = 1000});
  EXPECT_EQ(all.rows.size(), 100);
  EXPECT_EQ(all.max_row_norm_sq, 0.0);
}

TEST(RectMaxVol, VolumeGrowsWithEveryAddedRowAndIsTrackedExactly) {
  const Eigen::MatrixXd W = random_matrix(300, 15, 5);
  const cager::RectMaxVolResult r = cager::rect_maxvol(W, {.rows = 40});
  ASSERT_EQ(r.log_det_history.size(), static_cast<std::size_t>(r.added + 1));
  EXPECT_NEAR(r.log_det_initial, 2.0 * r.square.log_volume_final, 1e-12);
  for (std::size_t p = 0; p < r.log_det_history.size(); ++p) {
    // Every prefix of the selection: the recorded value is det(W_S^T W_S).
    const Eigen::MatrixXd S = rows_of(W, r.rows.head(15 + static_cast<Index>(p)));
    EXPECT_NEAR(r.log_det_history[p], log_det_gram(S), 1e-8) << "after " << p << " rows";
    if (p > 0) {
      EXPECT_GT(r.log_det_history[p], r.log_det_history[p - 1]);
    }
  }
  EXPECT_NEAR(r.log_det_final, log_det_gram(rows_of(W, r.rows)), 1e-8);
}

TEST(RectMaxVol, EachAddedRowIsTheGreedyBestByBruteForce) {
  // The lazy evaluation must make exactly the greedy choice: no other
  // unselected row would have given a larger det(W_S^T W_S) at that step.
  const Eigen::MatrixXd W = random_matrix(40, 5, 17);
  const cager::RectMaxVolResult r = cager::rect_maxvol(W, {.rows = 20});
  ASSERT_EQ(r.added, 15);
  for (Index p = 5; p < 20; ++p) {
    Eigen::VectorXi rows = r.rows.head(p + 1);
    const double chosen = log_det_gram(rows_of(W, rows));
    const std::set<int> before(r.rows.data(), r.rows.data() + p);
    for (int i = 0; i < 40; ++i) {
      if (before.count(i)) continue;
      rows(p) = i;
      EXPECT_LE(log_det_gram(rows_of(W, rows)), chosen + 1e-10) << "step " << p << ", row " << i;
    }
  }
}

TEST(RectMaxVol, KEqualToMGivesTheSquareMaxVol) {
  const Eigen::MatrixXd W = random_matrix(200, 25, 8);
  const cager::RectMaxVolResult r = cager::rect_maxvol(W, {.rows = 25});
  EXPECT_EQ(r.rows, cager::maxvol(W).rows);
  EXPECT_EQ(r.added, 0);
  EXPECT_EQ(r.log_det_history.size(), 1u);
  EXPECT_EQ(r.log_det_final, r.log_det_initial);
  // The largest unselected row norm of B = W W_H^{-1} is at most sqrt(m) (1 + delta).
  EXPECT_GT(r.max_row_norm_sq, 0.0);
  EXPECT_LE(r.max_row_norm_sq, 25 * std::pow(1.0 + 1e-2, 2) + 1e-9);
}

TEST(RectMaxVol, ToleranceStopsWhenEveryRowNormIsSmall) {
  const Eigen::MatrixXd W = random_matrix(500, 10, 21);
  const cager::RectMaxVolResult r = cager::rect_maxvol(W, {.rows = 500, .tolerance = 1.0});
  EXPECT_GT(r.added, 0);
  EXPECT_LT(r.rows.size(), 500);
  EXPECT_LE(r.max_row_norm_sq, 1.0);
  // Independently: C = W W_S^+ has every unselected row of norm <= 1, and
  // the stopping quantity is the largest of them.
  const Eigen::MatrixXd S = rows_of(W, r.rows);
  const Eigen::MatrixXd C = W * (S.transpose() * S).llt().solve(S.transpose());
  std::set<int> selected(r.rows.data(), r.rows.data() + r.rows.size());
  double largest = 0.0;
  for (Index i = 0; i < W.rows(); ++i)
    if (!selected.count(static_cast<int>(i))) largest = std::max(largest, C.row(i).squaredNorm());
  EXPECT_NEAR(largest, r.max_row_norm_sq, 1e-9);
  // Without the early stop the same matrix goes on to more rows.
  EXPECT_GT(cager::rect_maxvol(W, {.rows = 500}).rows.size(), r.rows.size());
}

TEST(RectMaxVol, RejectsBadInput) {
  EXPECT_THROW(cager::rect_maxvol(random_matrix(5, 8, 1)), cager::InvalidInputError);
  EXPECT_THROW(cager::rect_maxvol(random_matrix(50, 8, 1), {.rows = -1}), cager::InvalidInputError);
  EXPECT_THROW(cager::rect_maxvol(random_matrix(50, 8, 1), {.tolerance = -1.0}),
               cager::InvalidInputError);
  Eigen::MatrixXd rank_deficient = random_matrix(50, 8, 1);
  rank_deficient.col(3) = rank_deficient.col(2);
  EXPECT_THROW(cager::rect_maxvol(rank_deficient), cager::SolverError);
}

TEST(RectMaxVol, EncodeRecoversAGeneratedSequenceExactly) {
  const cager::Mesh cage = cager::test::box(1.0, 1.0, 1.5, 2, 2, 3);
  Eigen::MatrixXd P_R = cager::test::random_points(600, -0.9, 0.9, 21);
  P_R.col(2) *= 1.5;
  const Eigen::MatrixXd W = cager::compute_coordinates(cage.V, cage.F, P_R);
  const Eigen::MatrixXd cages = cager::test::animate_cage(cage.V, 6, "twist");
  cager::Sequence seq;
  seq.X = W * cages;
  for (Index k : {Index{0}, 3 * cage.V.rows()}) {
    cager::EncodeOptions o;
    o.solver = cager::Solver::rect_maxvol;
    o.rect_maxvol.rows = k;
    o.inversion.regularization = cager::Regularization::none;
    const cager::EncodeResult r = cager::encode(seq, cage.V, cage.F, o);
    EXPECT_EQ(r.rows.size(), (k == 0 ? 2 : 3) * cage.V.rows());
    EXPECT_LT((r.cages - cages).cwiseAbs().maxCoeff(), 1e-8 * cages.cwiseAbs().maxCoeff());
    EXPECT_LT(r.measures.l2_max, 1e-10);
    // W_S^T W_S = W_H^T W_H + (added rows): the smallest singular value can only grow.
    const cager::Conditioning square = cager::conditioning(W, r.selection.rows);
    EXPECT_GE(r.conditioning.sv_WH.tail(1)(0), square.sv_WH.tail(1)(0) * (1 - 1e-12));
  }
}

}  // namespace
