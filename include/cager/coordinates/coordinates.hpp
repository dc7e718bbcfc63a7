#pragma once
/// \file
/// The coordinate systems behind the fitting matrix F, dispatched by name.
/// Selection and inversion never see this: they only see F.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <string>
#include <string_view>

namespace cager {

enum class CoordinateSystem {
  mvc,       ///< mean value coordinates, m = #V
  green,     ///< Green coordinates, m = #V + #T (vertex positions, then one 3-vector per face)
  harmonic,  ///< harmonic coordinates on a grid, m = #V
};

std::string to_string(CoordinateSystem system);
/// Accepts "mvc", "green", "harmonic" (InvalidInputError otherwise).
CoordinateSystem parse_coordinate_system(std::string_view name);

struct CoordinatesOptions {
  CoordinateSystem system = CoordinateSystem::mvc;
  /// Harmonic coordinates: grid cells along the longest side of the cage's box.
  int hc_resolution = 64;
  ProgressCallback progress = {};
};

/// Number of unknowns m of the system for a cage with `cage_vertices` and `cage_faces`.
Index unknown_count(CoordinateSystem system, Index cage_vertices, Index cage_faces);

/// F (#P by m) such that `F * cage_unknowns(system, C, CF) ~= P`.
Eigen::MatrixXd compute_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                    const CoordinatesOptions& options = {});

/// The reference unknowns (m by 3): C itself for MVC and HC; for Green
/// coordinates C followed by the unit outward normal of every face.
Eigen::MatrixXd cage_unknowns(CoordinateSystem system, MatrixCRef C, IndexMatrixCRef CF);

}  // namespace cager
