#pragma once

#include "cli_common.hpp"

#include <cager/cagegen/cage_by_example.hpp>
#include <cager/cagegen/cagegen.hpp>
#include <cager/mesh.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace cager::cli {

struct CageCommandOptions {
  std::string mesh;    ///< reference mesh or point cloud (OBJ; no faces: a point cloud)
  std::string out;     ///< cage OBJ to write
  std::string report;  ///< JSON report (default: `out` with .json in place of .obj)
  std::string frames;  ///< with all_frames: the animation to enclose
  std::string compare; ///< another cage of the same shape to measure beside it
  Index vertices = CageGenOptions{}.target_vertices;
  double offset = CageGenOptions{}.offset;
  double resolution = CageGenOptions{}.resolution;
  bool separate_parts = false;
  bool all_frames = false;
  Index reference = 0;
  /// With frames (and not all_frames): plain automatic cage instead of caging by example.
  bool no_example = false;
  int example_iterations = 6;  ///< CageByExampleOptions::iterations
  std::string example_solver = "lsq";
  double example_gain = 300.0;  ///< CageByExampleOptions::gain
  double example_power = 2.0;   ///< CageByExampleOptions::power
};

/// The library options of `cager cage` (and of `encode --cage auto`).
CageGenOptions make_cage_options(const CageCommandOptions& o, ProgressCallback progress);

/// Builds a cage for frame `reference` of the sequence (the mesh's faces
/// used where it has any), or for every frame placed at it when `all_frames`.
CageGenResult build_auto_cage(const Mesh& mesh, const Sequence& sequence, Index reference,
                              bool all_frames, const CageGenOptions& options);

/// The automatic cage of `cager cage` and `encode --cage auto`: caging by
/// example (cage_by_example, its encode options `encode`) when the sequence
/// has frames and neither `o.no_example` nor `o.all_frames` is set, else
/// build_auto_cage. `example` receives the refinement's trace (null when none ran).
CageGenResult build_cage_maybe_by_example(const Mesh& mesh, const Sequence& sequence,
                                          const CageCommandOptions& o, const CageGenOptions& options,
                                          const EncodeOptions& encode, nlohmann::json& example);

/// One line on the refinement's first and chosen cages (empty for null).
std::string example_summary(const nlohmann::json& example);

/// The cage's counts, shape measures and stage timings as JSON.
nlohmann::json cage_report(const CageGenResult& result, const CageGenOptions& options);

/// The measures of any cage around the shape as JSON.
nlohmann::json cage_measures_json(const CageMeasures& m);

/// A few lines for people.
std::string cage_summary(const nlohmann::json& report);

/// Runs `cager cage`: reads, builds, writes the cage OBJ and its JSON report.
nlohmann::json run_cage(const CageCommandOptions& o, const GlobalOptions& global);

}  // namespace cager::cli
