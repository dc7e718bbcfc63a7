#pragma once
/// \file
/// Untangling of the frames: each frame's fitted cage moved, by outward and
/// tangential moves only, until it neither crosses itself nor leaves any of
/// that frame's input points outside.
///
/// A fitted cage folds where the shape bends: on the inner side of a joint
/// the surface compresses, and its faces cross a few rings from each other
/// (docs/benchmarks.md, "Crossing faces: local folds, mostly"). Undoing a
/// fold toward the reference cage's shape pushes the faces through the
/// points they hug there, and pushing them back out (enclose.hpp) folds them
/// again. The inner side of a bent joint is a concave part of the cage,
/// though, and there a vertex's neighbours' centroid lies outside the cage:
/// smoothing moves the surface outward, across the crease, where neither the
/// points nor the folds are. Per frame, in rounds:
/// 1. the crossing face pairs (self_intersections, what cage_validity counts)
///    and the points outside (w <= 1/2, fast_winding_numbers) are found; a
///    frame with neither is done;
/// 2. unfold: the vertices of the crossing faces and `rings` rings around
///    them (one more every 4 rounds) take `smoothing_steps` umbrella steps,
///    each vertex moved `step` of the way to its neighbours' centroid, with
///    the inward part of the move (along the vertex normal) dropped: the
///    surface slides and moves out, never in;
/// 3. enclose: each point still outside pushes the three vertices of its
///    closest cage face out along their normals, by how far the point is
///    beyond that face plus `margin`, and their neighbours by `spread` of it
///    (a vertex takes the largest push it gets).
/// With `stiffness` > 0, every move Delta of steps 2 and 3 is filtered
/// before it is made: mu (W^T W + mu I)^{-1} Delta, W the points' coordinates
/// of the cage vertices, mu = stiffness x trace(W^T W) / #V. A move that
/// would change the reconstruction of the points much is damped, one that
/// changes it little passes: the frames made valid keep most of their
/// accuracy, and fewer frames are (docs/benchmarks.md, "Untangled cages").
/// The rounds stop when the frame is valid, after `rounds`, or after 8
/// rounds that do not lower its count of crossing pairs plus points
/// outside. A frame not made valid keeps its fitted cage (a partial
/// untangling moves the cage away from the points without giving a valid
/// cage: on elastic-cow it tripled max Linf). A frame made valid is then moved back
/// toward its fit by bisection on the fraction of the move it keeps
/// (`relax_steps` halvings), to the least fraction found that is still
/// valid, unless that move still changes some point's reconstruction by
/// more than `max_change`. Every move is outward or tangential, so the cage grows: a cage
/// that neither folds nor leaves points out, at the cost of following the
/// points less closely where it bridges a crease.
/// Corrected coordinates (corrections.hpp), fitted to the untangled cages,
/// give that accuracy back.
///
/// Each frame depends only on its own fitted cage and points, so the frames
/// run in parallel, and an encode's outputs are the same bits whatever the
/// chunk of frames and the thread count.

#include <cager/measures/self_intersection.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <vector>

namespace cager {

struct UntangleOptions {
  /// Untangle the fitted cages (encode: off by default).
  bool enabled = false;
  /// How far past a point outside its closest face is pushed, fraction of
  /// the reference frame's bounding-box diagonal.
  double margin = 1e-4;
  /// Rounds of (find the crossings and the points outside, unfold, enclose), at most.
  int rounds = 40;
  /// Umbrella steps of a round's unfolding.
  int smoothing_steps = 3;
  /// Fraction of the way to the neighbours' centroid per step, in (0, 1].
  double step = 0.5;
  /// Rings of vertices around the crossing faces that are smoothed too (one
  /// more every 4 rounds).
  int rings = 0;
  /// Fraction of a vertex's push given to its neighbours, in [0, 1].
  double spread = 0.0;
  /// Halvings of the bisection that moves a frame made valid back toward its fit (0: none).
  int relax_steps = 6;
  /// The filter's mu = stiffness x trace(W^T W) / #V (0: moves unfiltered).
  /// Measured on the 500-vertex cages by example of four sequences
  /// (docs/benchmarks.md, "Untangled cages"): 1 lowers max Linf after
  /// corrections on all four (elastic-cow 7.33% to 5.37%) and leaves 4 to 45
  /// more frames invalid than 0.
  double stiffness = 0.0;
  /// A frame made valid whose move changes some point's reconstruction
  /// (W Delta) by more than this fraction of the diagonal keeps its fit
  /// instead (0: no limit, every frame it can make valid is). 0.01 keeps the
  /// corrected errors within a few percent of the plain encode's, and makes
  /// far fewer frames valid.
  double max_change = 0.0;
  /// What counts as crossing: the tolerance cage_validity uses by default.
  SelfIntersectionOptions intersection = {};
};

/// The factor-once part: the cage's one-ring neighbours and the filter.
struct UntanglePrecomputation {
  std::vector<std::vector<Index>> neighbours;  ///< per cage vertex, increasing
  Eigen::MatrixXd filter;                      ///< #V by #V, mu (W^T W + mu I)^{-1}; empty: none
  double margin = 0;                           ///< absolute
  double diagonal = 0;
  UntangleOptions options;
};

/// Per-frame outcome of untangle_frames.
struct UntangleResult {
  Eigen::VectorXi outside_before;    ///< points outside each fitted cage
  Eigen::VectorXi outside_after;     ///< points outside each returned cage
  Eigen::VectorXi crossings_before;  ///< crossing face pairs of each fitted cage
  Eigen::VectorXi crossings_after;   ///< crossing face pairs of each returned cage
  Eigen::VectorXi rounds;            ///< rounds run per frame (0: nothing to do)
  Eigen::VectorXd kept;              ///< fraction of the rounds' move each frame keeps (0: its fit)
  Eigen::VectorXd change;            ///< max_i ||W_i Delta|| / diagonal of the rounds' relaxed move (0: none)
};

/// W: #P by #V coordinates of the cage vertices (for Green coordinates, the
/// vertex columns); CF: the cage's faces (#F by 3, outward oriented, as every
/// cage cager accepts); diagonal: the reference points' bounding-box
/// diagonal. Throws InvalidInputError on an empty W, faces out of range,
/// options out of range or a non-positive diagonal, SolverError when
/// W^T W + mu I cannot be factorised.
UntanglePrecomputation precompute_untangle(MatrixCRef W, IndexMatrixCRef CF, double diagonal,
                                           const UntangleOptions& options = {});

/// Moves the cages (#V by 3c, every frame's vertex rows; changed in place) of
/// c frames until they neither cross themselves nor leave any of the points Q
/// (#P by 3c) of the same frames outside; W: the coordinates given to
/// precompute_untangle. Throws InvalidInputError on mismatched shapes or
/// faces out of range.
UntangleResult untangle_frames(const UntanglePrecomputation& pre, MatrixCRef W, IndexMatrixCRef CF,
                               Eigen::Ref<Eigen::MatrixXd> cages, MatrixCRef Q);

/// Appends the frames of `next` to `into` (the chunks of a streamed encode).
void append_untangle(UntangleResult& into, const UntangleResult& next);

}  // namespace cager
