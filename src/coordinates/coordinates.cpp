#include <cager/coordinates/coordinates.hpp>

#include <cager/coordinates/green.hpp>
#include <cager/coordinates/harmonic.hpp>
#include <cager/coordinates/mvc.hpp>
#include <cager/errors.hpp>

#include "internal/enum_names.hpp"

#include <string>

namespace cager {

std::string to_string(CoordinateSystem system) {
  if (auto name = internal::name_of(internal::kCoordinateSystemNames, system)) return *name;
  throw InvalidInputError("to_string: unknown coordinate system");
}

CoordinateSystem parse_coordinate_system(std::string_view name) {
  return internal::parse_name(internal::kCoordinateSystemNames, name, "coordinate system");
}

Index unknown_count(CoordinateSystem system, Index cage_vertices, Index cage_faces) {
  if (cage_vertices < 0 || cage_faces < 0)
    throw InvalidInputError("unknown_count: negative cage size");
  switch (system) {
    case CoordinateSystem::mvc:
    case CoordinateSystem::harmonic:
      return cage_vertices;
    case CoordinateSystem::green:
      return cage_vertices + cage_faces;
  }
  throw InvalidInputError("unknown_count: unknown coordinate system");
}

Eigen::MatrixXd compute_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                    const CoordinatesOptions& options) {
  // The callback given here, when there is one, reports for whichever system runs.
  const auto with_progress = [&options](auto system_options) {
    if (options.progress) system_options.progress = options.progress;
    return system_options;
  };
  switch (options.system) {
    case CoordinateSystem::mvc:
      return mean_value_coordinates(C, CF, P, with_progress(options.mvc));
    case CoordinateSystem::green:
      return green_coordinates(C, CF, P, with_progress(options.green));
    case CoordinateSystem::harmonic:
      return harmonic_coordinates(C, CF, P, with_progress(options.harmonic));
  }
  throw InvalidInputError("compute_coordinates: unknown coordinate system");
}

Eigen::MatrixXd cage_unknowns(CoordinateSystem system, MatrixCRef C, IndexMatrixCRef CF) {
  if (C.cols() != 3) throw InvalidInputError("cage_unknowns: C must be #V by 3");
  switch (system) {
    case CoordinateSystem::mvc:
    case CoordinateSystem::harmonic:
      return C;
    case CoordinateSystem::green: {
      Eigen::MatrixXd unknowns(C.rows() + CF.rows(), 3);
      unknowns.topRows(C.rows()) = C;
      unknowns.bottomRows(CF.rows()) = unit_face_normals(C, CF);
      return unknowns;
    }
  }
  throw InvalidInputError("cage_unknowns: unknown coordinate system");
}

}  // namespace cager
