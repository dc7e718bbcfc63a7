#pragma once
// Row-pivoted LU of a tall matrix, used to seed maxvol. Eigen's PartialPivLU
// handles square matrices only; this is the classic right-looking blocked
// variant (panel factorisation, triangular solve, one GEMM per block) so that
// almost all of the O(n m^2) work runs in Eigen's level-3 kernels.

#include <Eigen/Core>

namespace cager::internal {

struct PivotedLU {
  /// n by m, overwritten by L (unit lower, below the diagonal) and U (upper),
  /// rows in pivot order.
  Eigen::MatrixXd LU;
  /// perm(i) = original row that ended at position i; the first m are the pivots.
  Eigen::VectorXi perm;
  double log_abs_det = 0.0;  ///< log |det| of the pivot rows' submatrix (sum log|U_kk|)
  double min_abs_pivot = 0.0;
  double max_abs_pivot = 0.0;
};

/// Factorises A (n by m, n >= m: the caller checks). Never throws; a zero
/// pivot shows as min_abs_pivot == 0.
/// A is taken by value and factorised in place: move it in to save a copy.
PivotedLU pivoted_lu(Eigen::MatrixXd A, Eigen::Index block = 48);

}  // namespace cager::internal
