#pragma once
/// \file
/// Inversion of `P_t ~= W C_t` (SPEC section 4): the thin SVD of the fitting
/// matrix A (W_H for MaxVol, W for full least squares), optional sub-spectral
/// (Thiery et al. 2012, section 5) or global regularization, all folded into
/// one precomputed affine map `C_t = M b_t + offset` that encodes every frame
/// in a single matrix product.

#include <cager/inversion/terms.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <optional>
#include <string>
#include <string_view>

namespace cager {

enum class Regularization {
  none,      ///< plain pseudo-inverse
  spectral,  ///< sub-spectral: regularize only the last singular directions
  global,    ///< mu ||D C - d||^2 over the whole spectrum (the traditional baseline)
};

std::string to_string(Regularization reg);
Regularization parse_regularization(std::string_view name);

struct InversionOptions {
  Regularization regularization = Regularization::none;
  /// Sub-spectral: how many of the last singular directions are regularized,
  /// at most: never more than leave as many fitted to the data, so
  /// min(spectrum, m - spectrum) and none when m <= spectrum
  /// (spectral_directions). On a cube (m = 8) the paper's 20 used to
  /// regularize every direction, which with lambda = 1 ignores the data (the
  /// Laplacian's minimiser: all-zero cages). Unset: default_spectrum(m), the
  /// paper's 20 up to 400 unknowns and 5% of them beyond.
  std::optional<Index> spectrum = std::nullopt;
  /// Sub-spectral, adaptive: when > 0, regularize every direction with
  /// s_k < tau * s_1 instead of a fixed count.
  double spectrum_tau = 0.0;
  /// Sub-spectral weight in [0, 1]: 1 = only the term, 0 = only the data.
  double lambda = 1.0;
  /// Global regularization weight (mu >= 0).
  double mu = 1e-2;
  /// Ridge added to a singular normal matrix, relative to its largest diagonal entry.
  double ridge = 1e-12;
};

/// The precomputed map. `C_t = M b_t + offset (+ P C_{t-1} for temporal terms)
/// (+ frame t of frame_offsets for frame-dependent terms)`.
struct LinearInverse {
  Eigen::MatrixXd M;               ///< m by k
  Eigen::MatrixXd offset;          ///< m by 3 (zero when d = 0)
  Eigen::MatrixXd previous;        ///< m by m for a temporal term, else empty
  /// m by 3T for a term with frame_targets (N d_t, frame t in columns
  /// [3t, 3t+3)), else empty: the map then applies to those T frames only.
  Eigen::MatrixXd frame_offsets;
  Eigen::VectorXd singular_values; ///< of A, descending (m)
  Index regularized_directions = 0;///< |K| of the sub-spectral split
  bool ridge_added = false;        ///< the normal matrix needed the ridge
};

/// How many of the last of m singular directions the sub-spectral
/// regularization with `spectrum` regularizes: min(spectrum, m - spectrum),
/// clamped to [0, spectrum] (0 when m <= spectrum), so that at least as many
/// directions as are regularized stay fitted to the data.
Index spectral_directions(Index spectrum, Index m);

/// The sub-spectral count used when InversionOptions::spectrum is unset:
/// max(20, ceil(m / 20)). The paper's 20 was chosen for cages of a few hundred
/// vertices; a cage of 2,000 has a tail of ill-determined directions about
/// five times as long, and with 20 of them regularized its cage animation
/// blows up (horse-gallop: jitter ratio 28, every frame's cage tangled; 100
/// directions: jitter ratio 0.88; docs/benchmarks.md).
Index default_spectrum(Index m);

/// Thin singular values of A (k by m, k >= m), descending.
Eigen::VectorXd singular_values(MatrixCRef A);

/// Precomputes the map for the fitting matrix A (k by m, k >= m). `term` is
/// used by the spectral and global regularizations (ignored for none).
/// Throws InvalidInputError on bad shapes or options, SolverError when A is
/// rank deficient and unregularized.
LinearInverse precompute_inverse(MatrixCRef A, const RegularizationTerm& term,
                                 const InversionOptions& options = {});

/// Applies the map to targets B (k by 3T, frame t in columns [3t, 3t+3)).
/// \param initial for temporal maps, C_{-1} (m by 3), usually the reference unknowns.
/// \param first_frame the frame number of B's first frame, for a map with
/// frame_offsets applied to a chunk of the sequence (its columns
/// [3 first_frame, 3 (first_frame + T)) are used).
/// \returns the unknowns of every frame, m by 3T.
Eigen::MatrixXd apply_inverse(const LinearInverse& inverse, MatrixCRef B,
                              MatrixCRef initial = Eigen::MatrixXd(), Index first_frame = 0);

}  // namespace cager
