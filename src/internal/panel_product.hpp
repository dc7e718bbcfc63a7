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
#include <vector>

namespace cager::internal {

inline constexpr Eigen::Index kPanelRows = 256;

/// dst = A X (dst -= A X when `subtract`), dst A.rows() by X.cols(), one
/// panel of rows per task. dst must not alias A or X.
template <typename DerivedA, typename DerivedX, typename DerivedD>
void panel_product(const Eigen::MatrixBase<DerivedA>& A, const Eigen::MatrixBase<DerivedX>& X,
                   Eigen::MatrixBase<DerivedD>& dst, bool subtract = false) {
  const Eigen::Index n = A.rows();
  const Eigen::Index panels = (n + kPanelRows - 1) / kPanelRows;
  // Small products (the narrow panels of the recursive LU) stay on one
  // thread: a parallel region costs more than they do, far more when the
  // machine is oversubscribed and a barrier waits for a descheduled thread.
  const bool parallel = static_cast<double>(n) * static_cast<double>(A.cols()) * static_cast<double>(X.cols()) > 4e6;
  parallel_for(panels, [&](std::ptrdiff_t p) {
    const Eigen::Index r0 = p * kPanelRows, rows = std::min(kPanelRows, n - r0);
    if (subtract) dst.middleRows(r0, rows).noalias() -= A.middleRows(r0, rows) * X;
    else dst.middleRows(r0, rows).noalias() = A.middleRows(r0, rows) * X;
  }, parallel);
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
  // Evaluated once here: passed on as Eigen's Inverse expression, every
  // panel's product would compute the m by m inverse again.
  const Eigen::MatrixXd inverse = Eigen::PartialPivLU<Eigen::MatrixXd>(S).inverse();
  return panel_product(A, inverse);
}

/// The lower triangle of A^T A (A tall, n by m), as a symmetric rank-k update
/// per block of rows: a fixed number of blocks (not one per thread), each on
/// its own thread, summed in block order, so that the bytes do not depend on
/// the thread count. Only the lower triangle of the result is meaningful.
template <typename DerivedA>
Eigen::MatrixXd gram_lower(const Eigen::MatrixBase<DerivedA>& A) {
  const Eigen::Index n = A.rows(), m = A.cols();
  constexpr Eigen::Index kBlocks = 4, kMinRows = 1024;
  const Eigen::Index blocks = std::clamp<Eigen::Index>(n / kMinRows, 1, kBlocks);
  std::vector<Eigen::MatrixXd> partial(static_cast<std::size_t>(blocks));
  parallel_for(blocks, [&](std::ptrdiff_t b) {
    const Eigen::Index r0 = n * b / blocks, r1 = n * (b + 1) / blocks;
    Eigen::MatrixXd& G = partial[static_cast<std::size_t>(b)];
    G = Eigen::MatrixXd::Zero(m, m);
    G.template selfadjointView<Eigen::Lower>().rankUpdate(A.middleRows(r0, r1 - r0).transpose());
  });
  for (std::size_t b = 1; b < partial.size(); ++b)
    partial[0].template triangularView<Eigen::Lower>() += partial[b];
  return std::move(partial[0]);
}

}  // namespace cager::internal
