#pragma once
/// \file
/// A fit aimed at the worst point error: iteratively reweighted least squares
/// after Lawson (1961), the classical route from least squares to the
/// minimax (Chebyshev) fit of `B ~= A C`.
///
/// Least squares spreads its error evenly over the points: the few points it
/// fits worst (near the joints of a skinned animation, where a cage cannot
/// bend as sharply as the skin) are what the largest point error, Linf, sees.
/// Lawson's algorithm solves a sequence of weighted least-squares problems,
/// multiplying each point's weight by its residual after every solve, so that
/// the weight moves onto the points the fit serves worst; for one column of
/// targets and exponent 1 the weighted errors converge to the minimax error
/// from below (Lawson 1961; Cline 1972, "Rate of convergence of Lawson's
/// algorithm").
///
/// Here the weights are one per point (row of A), shared by every frame: the
/// weighted map `b_t -> C_t` is then still one matrix for all frames, and
/// each iteration costs one factorisation of the k by m matrix
/// `diag(sqrt(w)) A` (per-frame weights would cost one per frame). A point's
/// residual over the sequence is its worst frame (`FrameNorm::worst`, what
/// Linf measures) or its root mean square over the frames (`FrameNorm::rms`,
/// for which Lawson's monotone lower bound holds exactly: the point's
/// residual is then the Euclidean norm of a linear function of C).
///
/// Every weighted solve goes through precompute_inverse, so the sub-spectral
/// and global regularizations compose with it unchanged: they act on the
/// spectrum of the weighted matrix. The map returned is that of the solve
/// with the smallest largest point error, which is never worse than the
/// plain fit (solve 0 has unit weights).

#include <cager/inversion/inversion.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/inversion/terms.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <string>
#include <string_view>
#include <vector>

namespace cager {

/// How one point's residuals over the frames become its residual.
enum class FrameNorm {
  worst,  ///< max over frames of ||r_it|| (the point's Linf)
  rms,    ///< sqrt(mean over frames of ||r_it||^2)
};

std::string to_string(FrameNorm norm);
FrameNorm parse_frame_norm(std::string_view name);

struct LawsonOptions {
  /// The regularization of every weighted solve (as precompute_inverse).
  InversionOptions inversion = {};
  /// Reweighted solves after the plain one, at most. The iterations also
  /// stop at a fit exact to round-off (largest error <= 1e-12 max |B|).
  int iterations = 8;
  /// p in `w_i <- w_i r_i^p`: 1 is Lawson's; below 1 damps the update
  /// (slower, gentler on the mean error); above 1 hurries it.
  double exponent = 1.0;
  FrameNorm frame_norm = FrameNorm::worst;
  /// A solve counts as progress when it lowers the best largest point error
  /// by more than this fraction of it.
  double tolerance = 1e-3;
  /// Stop after this many solves in a row without progress.
  int patience = 2;
  /// The mean error the reweighting may spend: a solve whose rms point
  /// error exceeds (1 + rms_budget) times the plain fit's is not returned,
  /// and the iterations stop there (the rms error grows as the weights
  /// concentrate). Infinity: no limit.
  double rms_budget = 0.25;
  /// Weights are kept at or above this fraction of their mean: a point that
  /// the fit happens to meet exactly keeps a say, and no row of A is ever
  /// dropped entirely (which could leave the weighted fit rank deficient).
  double weight_floor = 1e-6;
  ProgressCallback progress = {};
};

/// What the iterations did. Errors are absolute (the units of B).
struct LawsonTrace {
  /// Per solve (index 0: unit weights, the plain fit): the largest point
  /// error max_{i,t} ||(A C_t - b_t)_i|| of that solve's map.
  std::vector<double> max_error;
  /// Per solve: the root mean square point error over every point and frame.
  std::vector<double> rms_error;
  /// Per solve, for unregularized fits only (else empty): a lower bound on
  /// the largest point error of *any* C, max_t sqrt(sum_i w_i ||r_it||^2)
  /// with the weights normalised to sum 1 (a weighted mean of squares is at
  /// most the largest square, and the weighted fit minimises it frame by
  /// frame). max_error / lower_bound says how far from the minimax fit a
  /// solve is.
  std::vector<double> lower_bound;
  /// Weights of the returned map (#rows of A, mean 1).
  Eigen::VectorXd weights;
  int best = 0;          ///< the solve returned
  bool stalled = false;  ///< stopped by `patience` before `iterations`
  bool over_budget = false;  ///< stopped at a solve over `rms_budget`
};

struct LawsonResult {
  /// The map of the best solve, applying to unweighted targets:
  /// `C_t = W b_t + offset (+ previous C_{t-1})`, W m by k. Its singular
  /// values are those of the weighted matrix.
  LinearInverse inverse;
  LawsonTrace trace;
};

/// Lawson's reweighted least squares for `B ~= A C` (A k by m, k >= m; B k
/// by 3T, frame t in columns [3t, 3t+3); each row of A is one point, whose
/// error in frame t is the norm of its 3 residuals).
/// \param term    as precompute_inverse (used by the regularizations)
/// \param initial C_{-1} for temporal terms (m by 3), as apply_inverse
/// Cost per iteration: one precompute_inverse of a k by m matrix and two
/// k by m by 3T products.
/// Throws InvalidInputError on bad shapes or options, SolverError as
/// precompute_inverse, Cancelled when the progress callback asks.
LawsonResult lawson_inverse(MatrixCRef A, MatrixCRef B, const RegularizationTerm& term,
                            MatrixCRef initial = Eigen::MatrixXd(),
                            const LawsonOptions& options = {});

/// The same with the targets read from `B` (B.points() = k rows, frame t the
/// targets of frame t), `chunk_frames` at a time (0: all at once): one pass
/// over the frames per solve, memory O(k m + k chunk). The result is the
/// same bits whatever the chunk (and those of the overload above).
/// Throws as above, and InvalidInputError for NaN or Inf targets, found when
/// their chunk is read.
LawsonResult lawson_inverse(MatrixCRef A, FrameSource& B, Index chunk_frames,
                            const RegularizationTerm& term, MatrixCRef initial = Eigen::MatrixXd(),
                            const LawsonOptions& options = {});

}  // namespace cager
