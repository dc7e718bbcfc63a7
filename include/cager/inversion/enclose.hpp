#pragma once
/// \file
/// Enclosure of the frames: each frame's fitted cage moved, as little as the
/// reconstruction allows, until it encloses that frame's input points again.
///
/// A least-squares fit of the cages follows the points where they are but
/// does not keep them inside: a cage with a few hundred vertices cannot
/// follow the skin's bulges, and a point the fit leaves outside is a point a
/// cage-based tool (a deformer, a collision proxy, an editor's cage) gets
/// wrong. On horse-gallop with its 500-vertex cage by example and full least
/// squares, 44 of the 48 frames leave points outside, up to 65 in one frame,
/// most of them barely (median 0.07%, at most 0.76% of the diagonal from the
/// cage): a small move of a few faces encloses them.
///
/// For one frame, with C the fitted cage (its #V vertex rows), W the #P by #V
/// coordinates of the vertices and Q the frame's input points:
/// 1. the points outside, w(q_i) <= 1/2 (generalised winding number, by
///    fast_winding_numbers, what cage_validity counts), are found;
/// 2. each gets a constraint: the point of the cage closest to it, sum_k
///    beta_k c_{v_k} on face f with outward unit normal n, must lie `margin`
///    beyond it along n, n . (sum_k beta_k c_{v_k}) = n . q_i + margin: a
///    linear equation in the cage, with f, beta and n frozen;
/// 3. the move Delta minimises ||W Delta||^2 + mu ||Delta||^2 (the change of
///    the reconstruction of every point, and a small ridge: vertices that
///    weigh little on the points do not fly off) plus
///    (1 / rho) ||A vec(Delta) - r||^2 for the constraints A and their
///    residuals r: by Woodbury, Delta = H^{-1} A^T (A H^{-1} A^T + I / rho)^{-1} r
///    with H = W^T W + mu I, whose inverse is computed once for all frames;
///    each round costs a k by k solve for k constraints;
/// 4. the constraints of every round are kept, and the rounds repeat until
///    no point is outside, `rounds` have run or `max_constraints` would be
///    passed. A frame ending with more
///    points outside than it started with gets its fitted cage back.
/// The constraints are soft (penalties), so the move is a trade: points the
/// cage cannot enclose without a large change of the reconstruction may stay
/// outside. Folds and self-intersections are not what it looks at: where two
/// parts of the shape touch (docs/benchmarks.md, "Contacts"), the cage parts
/// that enclose them still cross.
///
/// Each frame depends only on its own fitted cage and points, so the frames
/// run in parallel, and an encode's outputs are the same bits whatever the
/// chunk of frames and the thread count.

#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

struct EncloseOptions {
  /// Move the fitted cages until they enclose their frames (encode: off by default).
  bool enabled = false;
  /// How far inside the cage the closest cage point is moved past a point
  /// outside, fraction of the reference frame's bounding-box diagonal.
  double margin = 1e-3;
  /// mu = stiffness x trace(W^T W) / #V: the ridge that keeps the vertices
  /// that weigh little on the points in place.
  double stiffness = 0.1;
  /// 1 / rho = softness x trace(A H^{-1} A^T) / k: how soft each constraint is.
  /// 0.3: on the four sequences of docs/benchmarks.md it leaves a few more
  /// points outside than 0.01 but costs at most 13% of mean L2 and 5% of max
  /// Linf, instead of 34% and 41%.
  double softness = 0.3;
  /// Rounds of (find the points outside, add their constraints, move), at most.
  int rounds = 16;
  /// Constraints of one frame, at most: the rounds stop before a round whose
  /// points outside would take the frame past it, and a frame with more
  /// points outside than this is left as fitted (a cage that far from its
  /// frame is not a matter of a few faces). Each round's solve is cubic in
  /// the constraints.
  Index max_constraints = 1000;
};

/// The factor-once part: H^{-1} for the vertex coordinates.
struct EnclosePrecomputation {
  Eigen::MatrixXd H_inverse;  ///< #V by #V, (W^T W + mu I)^{-1}
  double margin = 0;          ///< absolute
  EncloseOptions options;
};

/// Per-frame outcome of enclose_frames.
struct EncloseResult {
  Eigen::VectorXi outside_before;  ///< points outside each fitted cage
  Eigen::VectorXi outside_after;   ///< points outside each returned cage
  Eigen::VectorXi rounds;          ///< rounds run per frame (0: nothing to do)
  Eigen::VectorXi reverted;        ///< 1 where the fitted cage was kept back
};

/// W: #P by #V coordinates of the cage vertices (for Green coordinates, the
/// vertex columns), diagonal: the reference points' bounding-box diagonal.
/// Throws InvalidInputError on an empty W, options out of range or a
/// non-positive diagonal, SolverError when H cannot be factorised.
EnclosePrecomputation precompute_enclose(MatrixCRef W, double diagonal, const EncloseOptions& options = {});

/// Moves the cages (#V by 3c, every frame's vertex rows; changed in place) of
/// c frames until they enclose the points Q (#P by 3c) of the same frames.
/// Throws InvalidInputError on mismatched shapes or face indices out of range.
EncloseResult enclose_frames(const EnclosePrecomputation& pre, IndexMatrixCRef CF,
                             Eigen::Ref<Eigen::MatrixXd> cages, MatrixCRef Q);

/// Appends the frames of `next` to `into` (the chunks of a streamed encode).
void append_enclose(EncloseResult& into, const EncloseResult& next);

}  // namespace cager
