#pragma once
// Tall-times-small matrix products by row panels.
//
// Eigen sizes its GEMM blocking from the cache sizes the CPU reports. On
// virtual machines carved out of many-core servers the reported L3 is the
// whole package's (hundreds of MiB), so Eigen picks blocks no core can keep in
// cache, and the n-by-m-times-m-by-m products this library is made of (n
// points, m cage unknowns) run 2 to 4 times below the machine's speed. Cutting
// the tall factor into panels of a few hundred rows keeps every panel's
// product in L1/L2 whatever the reported sizes, and gives the threads
// independent work with no shared output.

#include "internal/parallel.hpp"

#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>

namespace cager::internal {

inline constexpr Eigen::Index kPanelRows = 256;

/// dst = A X (dst -= A X when `subtract`), dst A.rows() by X.cols(), one
/// panel of rows per task. dst must not alias A or X.
template <typename DerivedA, typename DerivedX, typename DerivedD>
void panel_product(const Eigen::MatrixBase<DerivedA>& A, const Eigen::MatrixBase<DerivedX>& X,
                   Eigen::MatrixBase<DerivedD>& dst, bool subtract = false) {
  const Eigen::Index n = A.rows();
  const Eigen::Index panels = (n + kPanelRows - 1) / kPanelRows;
  parallel_for(panels, [&](std::ptrdiff_t p) {
    const Eigen::Index r0 = p * kPanelRows, rows = std::min(kPanelRows, n - r0);
    if (subtract) dst.middleRows(r0, rows).noalias() -= A.middleRows(r0, rows) * X;
    else dst.middleRows(r0, rows).noalias() = A.middleRows(r0, rows) * X;
  });
}

/// A X by row panels, as a new matrix.
template <typename DerivedA, typename DerivedX>
Eigen::MatrixXd panel_product(const Eigen::MatrixBase<DerivedA>& A, const Eigen::MatrixBase<DerivedX>& X) {
  Eigen::MatrixXd dst(A.rows(), X.cols());
  panel_product(A, X, dst);
  return dst;
}

/// A S^{-1} (S square and invertible) by row panels: MaxVol's coefficient
/// matrix B = W W_H^{-1}. The inverse is formed explicitly because it is m by
/// m and then multiplies n >> m rows.
template <typename DerivedA>
Eigen::MatrixXd times_inverse(const Eigen::MatrixBase<DerivedA>& A, const Eigen::Ref<const Eigen::MatrixXd>& S) {
  return panel_product(A, Eigen::PartialPivLU<Eigen::MatrixXd>(S).inverse());
}

}  // namespace cager::internal
