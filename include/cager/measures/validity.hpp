#pragma once
/// \file
/// Is a cage animation a valid cage in every frame? Per frame t of the
/// deformed cage C_t (with the faces CF of the reference cage) and the points
/// it should enclose (the decoded points F C_t, or the input frames):
/// - the points it leaves outside: generalized winding number w <= 1/2;
/// - the points in folded regions: w >= 3/2 (covered twice) or w <= -1/2
///   (inverted; such a point also counts as outside);
/// - the smallest and largest winding number;
/// - the self-intersecting face pairs of C_t (self_intersection.hpp);
/// and, given the reference frames X, the worst point error ||Q_ti - X_ti||
/// with its point and frame.
///
/// The winding numbers are those of `fast_winding_numbers` (exact: the
/// classification is the one the exact solid-angle sum gives). Cost per frame:
/// O(#F log #F + #P k) with k the faces of one grid cell, plus the box pairs
/// of the sweep; in parallel over frames, deterministic whatever the thread
/// count.

#include <cager/measures/self_intersection.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

struct ValidityOptions {
  double outside = 0.5;         ///< outside when w <= outside
  double covered_twice = 1.5;   ///< folded when w >= covered_twice
  double inverted = -0.5;       ///< folded when w <= inverted
  bool self_intersections = true;  ///< also find the self-intersecting face pairs
  SelfIntersectionOptions intersection = {};
  /// A crossing pair of faces at most this many face rings apart in the
  /// cage's connectivity (faces sharing a vertex are one ring apart) is a
  /// local fold of the surface; farther apart, two parts of the cage meet.
  /// The first is a matter of the cage's own smoothness, the second of
  /// parts of the shape coming close. 0: no pair is called local.
  int local_rings = 5;
};

struct ValidityResult {
  // Per frame (T entries each).
  Eigen::VectorXi outside;             ///< points with w <= options.outside
  Eigen::VectorXi folded;              ///< points with w >= covered_twice or w <= inverted (the sum of:)
  Eigen::VectorXi covered_twice;       ///< points with w >= covered_twice
  Eigen::VectorXi inverted;            ///< points with w <= inverted
  Eigen::VectorXd winding_min;         ///< smallest w (0 without points)
  Eigen::VectorXd winding_max;         ///< largest w (0 without points)
  Eigen::VectorXi self_intersections;  ///< intersecting face pairs (0 when not asked)
  Eigen::VectorXi local_intersections; ///< of those, the pairs within options.local_rings: local folds
  Eigen::VectorXi degenerate_faces;    ///< faces of (near) zero area
  Eigen::VectorXi exact_evaluations;   ///< points evaluated by the exact solid-angle sum
  Eigen::VectorXd error_max;           ///< max_i ||Q_ti - X_ti|| (empty without the reference)

  // Over frames.
  Index outside_max = 0, folded_max = 0, self_intersections_max = 0;
  /// The most pairs in a frame that are local folds, and that are not (two
  /// parts of the cage meeting).
  Index local_intersections_max = 0, distant_intersections_max = 0;
  double outside_mean = 0, folded_mean = 0, self_intersections_mean = 0;
  double winding_min_all = 0, winding_max_all = 0;
  Index frames_invalid = 0;      ///< frames with an outside point, a fold or a self-intersection
  double worst_error = 0;        ///< max over frames and points of ||Q_ti - X_ti||
  Index worst_error_point = -1;  ///< its point (vertex) index
  Index worst_error_frame = -1;  ///< its frame
  double worst_error_fraction = 0;  ///< worst_error / bounding-box diagonal of the reference's frame 0

  bool valid() const { return frames_invalid == 0; }
};

/// Validity of the cage animation `cages` (#V' by 3T, #V' >= #V: rows past
/// the cage's vertices, such as Green coordinates' face unknowns, are
/// ignored) with faces CF (#F by 3) against the points Q (#P by 3T).
/// Throws InvalidInputError on bad shapes or indices.
ValidityResult cage_validity(MatrixCRef cages, IndexMatrixCRef CF, MatrixCRef Q,
                             const ValidityOptions& options = {});

/// The same, with the point errors of Q against the reference frames X (#P by 3T).
ValidityResult cage_validity(MatrixCRef cages, IndexMatrixCRef CF, MatrixCRef Q, MatrixCRef X,
                             const ValidityOptions& options = {});

/// Appends the frames of `next` (cage_validity of the frames that follow
/// those of `r`; both without reference frames) to `r`, and recomputes the
/// aggregates over all the frames: the result of one cage_validity of all.
/// InvalidInputError when either has point errors.
void append_validity(ValidityResult& r, const ValidityResult& next);

}  // namespace cager
