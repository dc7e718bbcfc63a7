#pragma once
/// \file
/// Mean value coordinates for closed triangle meshes
/// (Ju, Schaefer, Warren 2005, "Mean value coordinates for closed triangular meshes").

#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

struct MvcOptions {
  /// Distances below `epsilon * cage diagonal` count as zero: a point that
  /// close to a cage vertex gets that vertex's unit weight, to an edge or a
  /// face the linear interpolation on it (the coordinates are continuous there).
  double epsilon = 1e-10;
  ProgressCallback progress = {};
};

/// Mean value coordinates of the points P (#P by 3) against the closed,
/// consistently oriented triangle cage (C #V by 3, CF #T by 3).
/// \returns #P by #V; rows sum to 1 and `W * C == P` to round-off for points
/// inside and outside the cage, on its faces, edges and vertices.
/// Parallel over points; deterministic.
Eigen::MatrixXd mean_value_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                       const MvcOptions& options = {});

}  // namespace cager
