#pragma once
// The cage builder's pieces that caging by example reuses: a build that also
// returns its accepted wrap, and a rebuild from that wrap with an importance
// per wrap vertex (the wrap is the expensive step: it is built once).

#include <cager/cagegen/cagegen.hpp>
#include <cager/mesh.hpp>

#include <optional>
#include <string>
#include <vector>

namespace cager::internal {

/// build_cage(V, F, options), also returning the wrap it accepted.
CageGenResult build_cage_keeping_wrap(MatrixCRef V, IndexMatrixCRef F, const CageGenOptions& options,
                                      Mesh& wrap);

/// Simplifies `wrap` (the one `first` was built from, around V, F) again with
/// an importance per wrap vertex (HullSimplifyOptions::importance) and checks
/// the result as the builder does. Empty, with `problem` set, when the check fails.
std::optional<CageGenResult> rebuild_cage(const Mesh& wrap, MatrixCRef V, IndexMatrixCRef F,
                                          const CageGenResult& first, const CageGenOptions& options,
                                          const std::vector<double>& importance, std::string& problem);

}  // namespace cager::internal
