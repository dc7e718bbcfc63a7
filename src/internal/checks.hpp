#pragma once
// The input check shared by every coordinate system (never installed).

#include <cager/types.hpp>

#include <string_view>

namespace cager::internal {

/// Throws InvalidInputError, its text prefixed by `where` (the function
/// checking), unless C is #V by 3 with #V >= kMinCageVertices, CF is #T by 3
/// with #T >= kMinCageFaces and every index in [0, #V), P is #P by 3, and C
/// and P are finite. The shapes only: whether the cage is closed and
/// oriented is check_cage's question.
void check_cage_and_points(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P, std::string_view where);

}  // namespace cager::internal
