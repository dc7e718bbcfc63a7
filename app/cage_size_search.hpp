#pragma once
// `encode --cage auto` with --target-linf, --target-l2 or --max-bytes: the
// library's size search (cager/cagegen/cage_size.hpp) over what the encode
// command would build, fit and pack.

#include "cli_common.hpp"
#include "cmd_encode.hpp"

#include <cager/cagegen/cage_size.hpp>
#include <cager/mesh.hpp>

#include <nlohmann/json.hpp>

#include <optional>

namespace cager::cli {

/// The goal the options ask for, or none (then --cage-vertices is used).
/// Throws InvalidInputError when more than one is given, a value is not
/// positive, or one is given without --cage auto.
std::optional<CageSizeOptions> cage_size_goal(const EncodeCommandOptions& o);

struct CageSizeChoice {
  Index target_vertices = 0;  ///< the builder's count to encode with
  nlohmann::json report;      ///< goal, every trial and the choice
};

/// Tries automatic cages of several sizes for `seq` (each built, encoded as
/// the options say, and packed with --bits when the goal is a byte budget),
/// prints each trial and the choice on stderr (unless --quiet) and returns
/// the chosen count. A goal that no tried size meets is a warning.
CageSizeChoice choose_cage_size(const EncodeCommandOptions& o, const CageSizeOptions& goal, const Mesh& mesh,
                                const Sequence& seq, const GlobalOptions& global, Warnings& warnings,
                                ProgressCallback progress);

}  // namespace cager::cli
