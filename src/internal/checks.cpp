#include "internal/checks.hpp"

#include <cager/errors.hpp>
#include <cager/mesh.hpp>

#include <string>

namespace cager::internal {

void check_cage_and_points(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P, std::string_view where) {
  const std::string at = std::string(where) + ": ";
  if (C.cols() != 3 || C.rows() < kMinCageVertices)
    throw InvalidInputError(at + "cage vertices must be #V by 3 with #V >= " + std::to_string(kMinCageVertices) +
                            ", got " + std::to_string(C.rows()) + " by " + std::to_string(C.cols()));
  if (CF.cols() != 3 || CF.rows() < kMinCageFaces)
    throw InvalidInputError(at + "cage faces must be #T by 3 with #T >= " + std::to_string(kMinCageFaces) +
                            ", got " + std::to_string(CF.rows()) + " by " + std::to_string(CF.cols()));
  if (P.cols() != 3)
    throw InvalidInputError(at + "points must be #P by 3, got " + std::to_string(P.rows()) + " by " +
                            std::to_string(P.cols()));
  if (!C.allFinite()) throw InvalidInputError(at + "cage vertices contain NaN or infinity");
  if (!P.allFinite()) throw InvalidInputError(at + "points contain NaN or infinity");
  if (CF.minCoeff() < 0 || CF.maxCoeff() >= C.rows())
    throw InvalidInputError(at + "cage face index out of range [0, " + std::to_string(C.rows()) + ")");
}

}  // namespace cager::internal
