#pragma once
/// \file
/// Maximum-volume square submatrix (Goreinov, Oseledets, Savostyanov,
/// Tyrtyshnikov, Zamarashkin 2010, "How to find a good submatrix"): the rows
/// of W whose points become the deformation handles of the inversion.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <vector>

namespace cager {

struct MaxVolOptions {
  /// Stop when every |B_ij| <= 1 + delta, B = W W_H^{-1}. Floored at 1e-12,
  /// since round-off makes the selected rows of B read 1 + O(eps).
  double delta = 1e-2;
  /// Safety bound on swaps (0: 100 m). Reaching it is reported, not thrown.
  Index max_iterations = 0;
  /// Return B = W W_H^{-1} (#P by m) in MaxVolResult::coefficients: it is
  /// computed anyway, and conditioning() uses it to get the spectrum of W.
  bool keep_coefficients = false;
  ProgressCallback progress = {};
};

struct MaxVolResult {
  Eigen::VectorXi rows;           ///< m selected row indices into W (order matches W's columns)
  Eigen::VectorXi initial_rows;   ///< the pivoted-LU start the swaps began from
  Index iterations = 0;           ///< number of row swaps performed
  bool converged = false;         ///< stopping rule reached (not the iteration bound)
  double max_abs_coefficient = 0; ///< max |B_ij| at exit (<= 1 + delta when converged)
  double log_volume_initial = 0;  ///< log |det W[initial_rows, :]|
  double log_volume_final = 0;    ///< log |det W[rows, :]|
  /// log|det| after each swap (starts with the initial value); non-decreasing.
  std::vector<double> log_volume_history;
  /// B = W W_H^{-1} at exit (#P by m) when MaxVolOptions::keep_coefficients; else empty.
  Eigen::MatrixXd coefficients;
};

/// Rows of W (#P by m, #P >= m, full column rank) chosen by partial pivoting
/// in a blocked LU factorisation: a well-conditioned start for maxvol.
/// Throws SolverError if W is (numerically) rank deficient.
Eigen::VectorXi lu_pivot_rows(MatrixCRef W);

/// MaxVol from a pivoted-LU start, stopped by the rule above. For #P > 8 m
/// the swaps run on candidate rows and a GEMM over all of W certifies the
/// rule (see the .cpp); the start is then the LU pivots of the candidates.
/// Cost O(#P m^2) per certification, O(candidates m) per swap.
MaxVolResult maxvol(MatrixCRef W, const MaxVolOptions& options = {});

}  // namespace cager
