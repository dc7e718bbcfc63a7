#include "internal/blocked_lu.hpp"
#include "internal/panel_product.hpp"

#include <cmath>
#include <limits>

namespace cager::internal {

PivotedLU pivoted_lu(Eigen::MatrixXd A, Eigen::Index block) {
  using Eigen::Index;
  const Index n = A.rows(), m = A.cols();
  PivotedLU r;
  r.LU = std::move(A);
  r.perm = Eigen::VectorXi::LinSpaced(static_cast<int>(n), 0, static_cast<int>(n) - 1);
  Eigen::MatrixXd& M = r.LU;
  r.min_abs_pivot = std::numeric_limits<double>::infinity();
  for (Index k0 = 0; k0 < m; k0 += block) {
    const Index kb = std::min(block, m - k0);
    // Unblocked panel factorisation of columns [k0, k0 + kb).
    for (Index k = k0; k < k0 + kb; ++k) {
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
      const Index rest = k0 + kb - k - 1;
      if (rest > 0)
        M.block(k + 1, k + 1, n - k - 1, rest).noalias() -=
            M.col(k).segment(k + 1, n - k - 1) * M.row(k).segment(k + 1, rest);
    }
    const Index right = m - k0 - kb;
    if (right == 0) continue;
    // U12 = L11^{-1} A12, then the trailing GEMM update.
    M.block(k0, k0 + kb, kb, right) = M.block(k0, k0, kb, kb)
                                          .triangularView<Eigen::UnitLower>()
                                          .solve(M.block(k0, k0 + kb, kb, right));
    auto trailing = M.block(k0 + kb, k0 + kb, n - k0 - kb, right);
    panel_product(M.block(k0 + kb, k0, n - k0 - kb, kb), M.block(k0, k0 + kb, kb, right), trailing,
                  /*subtract=*/true);
  }
  if (m == 0) r.min_abs_pivot = 0.0;
  return r;
}

}  // namespace cager::internal
