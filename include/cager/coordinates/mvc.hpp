#pragma once
/// \file
/// Mean value coordinates for closed triangle meshes
/// (Ju, Schaefer, Warren 2005, "Mean value coordinates for closed triangular meshes",
/// ACM TOG 24(3)).

#include <Eigen/Core>
#include <cager/types.hpp>

namespace cager {

struct MvcOptions {
  /// Distances below `epsilon * cage diagonal` count as zero: a point that
  /// close to a cage vertex gets that vertex's unit weight, to an edge or a
  /// face the linear interpolation on it (the coordinates are continuous there).
  double epsilon = 1e-10;
  /// Called from the calling thread with stage "mean value coordinates".
  ProgressCallback progress = {};
};

/// Mean value coordinates of the points P (#P by 3) against the closed,
/// consistently oriented triangle cage (C #V by 3, CF #T by 3, 0-based), after
/// Ju, Schaefer and Warren's robust closed-mesh evaluation, in an equivalent
/// vector form (no acos, one arc per cage edge).
///
/// Boundary policy, with `tol = options.epsilon * cage diagonal`: within tol of
/// a cage vertex the row is that vertex's unit weight; within tol of an edge,
/// the linear interpolation of its two vertices; within tol of a face, the
/// face's barycentric coordinates (zero elsewhere). A face whose plane holds
/// the point (within tol) outside the face contributes nothing; one whose
/// plane passes close by is evaluated so that its small contribution keeps its
/// digits. Snapping to the boundary moves the weights by O(epsilon) only.
///
/// \returns #P by #V; rows sum to 1 and `W * C == P` to round-off for points
/// inside and outside the cage (MVC are defined everywhere off the cage), on
/// its faces, edges and vertices; positive inside a convex cage. Far outside,
/// the weights themselves lose digits (about 5e-9 at 20 radii from a sphere cage).
/// \throws InvalidInputError on wrong shapes, a face index out of range, a
/// NaN or infinite coordinate, or a row whose weights do not sum to a finite
/// non-zero value (a cage far from closed). Cancelled when the progress
/// callback returns false.
/// Parallel over points; the result does not depend on the thread count.
Eigen::MatrixXd mean_value_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                       const MvcOptions& options = {});

}  // namespace cager
