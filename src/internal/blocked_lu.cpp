#include "internal/blocked_lu.hpp"
#include "internal/panel_product.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cager::internal {

namespace {

using Eigen::Index;

/// Unblocked factorisation of columns [c0, c1) (rows c0 to n), swapping whole rows.
void factor_unblocked(PivotedLU& r, Index c0, Index c1) {
  Eigen::MatrixXd& M = r.LU;
  const Index n = M.rows();
  for (Index k = c0; k < c1; ++k) {
    Index p = 0;
    const double pivot = M.col(k).segment(k, n - k).cwiseAbs().maxCoeff(&p);
    p += k;
    if (p != k) {
      M.row(k).swap(M.row(p));
      std::swap(r.perm(k), r.perm(p));
    }
    r.min_abs_pivot = std::min(r.min_abs_pivot, pivot);
    r.max_abs_pivot = std::max(r.max_abs_pivot, pivot);
    if (pivot == 0.0) {
      r.log_abs_det = -std::numeric_limits<double>::infinity();
      continue;
    }
    r.log_abs_det += std::log(pivot);
    M.col(k).segment(k + 1, n - k - 1) /= M(k, k);
    const Index rest = c1 - k - 1;
    if (rest > 0)
      M.block(k + 1, k + 1, n - k - 1, rest).noalias() -=
          M.col(k).segment(k + 1, n - k - 1) * M.row(k).segment(k + 1, rest);
  }
}

/// Right-looking blocked factorisation of columns [c0, c1). Each block of
/// columns is itself factorised blocked (recursively, on narrower blocks):
/// the unblocked rank-one updates of a tall panel stream the whole panel
/// through memory once per column, which for 40k rows by 48 columns costs
/// more than all the level-3 work. Only the narrowest panels run unblocked.
void factor_blocked(PivotedLU& r, Index c0, Index c1, Index block) {
  Eigen::MatrixXd& M = r.LU;
  const Index n = M.rows();
  for (Index k0 = c0; k0 < c1; k0 += block) {
    const Index kb = std::min(block, c1 - k0);
    if (kb <= 8) factor_unblocked(r, k0, k0 + kb);
    else factor_blocked(r, k0, k0 + kb, std::max<Index>(4, kb / 4));
    const Index right = c1 - k0 - kb;
    if (right == 0) continue;
    // U12 = L11^{-1} A12, then the trailing GEMM update (within [c0, c1)).
    M.block(k0, k0 + kb, kb, right) = M.block(k0, k0, kb, kb)
                                          .triangularView<Eigen::UnitLower>()
                                          .solve(M.block(k0, k0 + kb, kb, right));
    auto trailing = M.block(k0 + kb, k0 + kb, n - k0 - kb, right);
    panel_product(M.block(k0 + kb, k0, n - k0 - kb, kb), M.block(k0, k0 + kb, kb, right), trailing,
                  /*subtract=*/true);
  }
}

}  // namespace

PivotedLU pivoted_lu(Eigen::MatrixXd A, Eigen::Index block) {
  const Index n = A.rows(), m = A.cols();
  PivotedLU r;
  r.LU = std::move(A);
  r.perm = Eigen::VectorXi::LinSpaced(static_cast<int>(n), 0, static_cast<int>(n) - 1);
  r.min_abs_pivot = std::numeric_limits<double>::infinity();
  factor_blocked(r, 0, m, std::max<Index>(block, 1));
  if (m == 0) r.min_abs_pivot = 0.0;
  return r;
}

}  // namespace cager::internal
