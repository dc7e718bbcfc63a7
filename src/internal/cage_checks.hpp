#pragma once
// The input checks that every cage-based coordinate system starts with
// (never installed).

#include <cager/errors.hpp>
#include <cager/mesh.hpp>
#include <cager/types.hpp>

#include <string>

namespace cager::internal {

/// Throws InvalidInputError, prefixed "WHO: ", unless the cage C (#V by 3),
/// CF (#F by 3) and the points P (#P by 3) have 3 columns, the cage has at
/// least a tetrahedron's vertices and faces, C and P are finite and CF
/// indexes C.
inline void check_cage_and_points(const std::string& who, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) {
  if (C.cols() != 3 || CF.cols() != 3 || P.cols() != 3)
    throw InvalidInputError(who + ": C, CF and P must have 3 columns");
  if (C.rows() < kMinCageVertices || CF.rows() < kMinCageFaces)
    throw InvalidInputError(who + ": the cage needs at least 4 vertices and 4 faces");
  if (!C.allFinite() || !P.allFinite()) throw InvalidInputError(who + ": C and P must be finite");
  if (CF.minCoeff() < 0 || CF.maxCoeff() >= C.rows()) throw InvalidInputError(who + ": face index out of range");
}

}  // namespace cager::internal
