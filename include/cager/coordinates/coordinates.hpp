#pragma once
/// \file
/// The coordinate systems behind the fitting matrix W, dispatched by name.
/// Selection and inversion never see this: they only see W.

#include <cager/coordinates/green.hpp>
#include <cager/coordinates/harmonic.hpp>
#include <cager/coordinates/mvc.hpp>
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

/// The system and the options of each: only those of `system` are used.
struct CoordinatesOptions {
  CoordinateSystem system = CoordinateSystem::mvc;
  MvcOptions mvc = {};
  GreenOptions green = {};
  /// Harmonic coordinates: `harmonic.resolution` is the grid cells along the
  /// longest side of the cage's box.
  HarmonicOptions harmonic = {};
  /// When set, replaces the progress callback of the system's own options.
  ProgressCallback progress = {};
};

/// Number of unknowns m of the system for a cage with `cage_vertices` and `cage_faces`.
Index unknown_count(CoordinateSystem system, Index cage_vertices, Index cage_faces);

/// W (#P by m) such that `W * cage_unknowns(system, C, CF) ~= P`.
Eigen::MatrixXd compute_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                    const CoordinatesOptions& options = {});

/// The reference unknowns (m by 3): C itself for MVC and HC; for Green
/// coordinates C followed by the unit outward normal of every face.
Eigen::MatrixXd cage_unknowns(CoordinateSystem system, MatrixCRef C, IndexMatrixCRef CF);

}  // namespace cager
