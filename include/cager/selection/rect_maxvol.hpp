#pragma once
/// \file
/// Rectangular maximum-volume submatrix (Mikhalev and Oseledets 2018,
/// "Rectangular maximum-volume submatrices and their applications", Linear
/// Algebra Appl. 538): k >= m rows of W whose submatrix W_S (k by m) has a
/// large rectangular volume sqrt(det(W_S^T W_S)). The extra rows turn the
/// square MaxVol inversion into a small least-squares fit, which trades a
/// little of the handles' stability for accuracy.

#include <cager/selection/maxvol.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <vector>

namespace cager {

struct RectMaxVolOptions {
  /// Rows to select, k (0: 2 m); clamped to [m, #P].
  Index rows = 0;
  /// The paper's early stop: when > 0, stop before k rows once every
  /// unselected row has ||C_i|| <= tolerance (C = W W_S^+). 0: always k rows.
  double tolerance = 0.0;
  /// Options of the square MaxVol that gives the first m rows.
  MaxVolOptions maxvol = {};
  ProgressCallback progress = {};
};

struct RectMaxVolResult {
  /// Selected rows: the m square MaxVol rows first (order matches W's columns),
  /// then the added rows in the order they were chosen.
  Eigen::VectorXi rows;
  Index added = 0;              ///< rows added to the square selection (rows.size() - m)
  MaxVolResult square;          ///< the square MaxVol start and its statistics
  double log_det_initial = 0;   ///< log det(W_H^T W_H) of the square start (= 2 log|det W_H|)
  double log_det_final = 0;     ///< log det(W_S^T W_S) of the final selection
  /// log det(W_S^T W_S) after each added row (starts with the initial value);
  /// non-decreasing: row i multiplies det by 1 + ||C_i||^2.
  std::vector<double> log_det_history;
  /// max ||C_i||^2 over the unselected rows at exit (the paper's stopping quantity;
  /// 0 when every row is selected).
  double max_row_norm_sq = 0;
};

/// Greedy rectangular MaxVol: start from `maxvol(W)`, then repeatedly add the
/// unselected row i with the largest ||C_i||^2, C = W W_S^+ (adding row i
/// multiplies det(W_S^T W_S) by 1 + ||C_i||^2), up to k rows.
/// W is #P by m, #P >= m, full column rank. Cost: the square MaxVol, one
/// #P by m level-3 solve, and O(m^2) per added row and per re-evaluated row
/// (row norms only shrink as rows are added, so stale norms are upper bounds
/// and most rows are never re-evaluated).
/// Throws InvalidInputError on bad shapes or options, SolverError if W is
/// rank deficient.
RectMaxVolResult rect_maxvol(MatrixCRef W, const RectMaxVolOptions& options = {});

}  // namespace cager
