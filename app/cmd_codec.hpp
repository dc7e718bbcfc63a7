#pragma once
// The applications of a cage animation: `.cager` packing, unpacking, info, and
// animation transfer.

#include "cli_common.hpp"

#include <cager/codec/cager_file.hpp>
#include <cager/codec/pack.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace cager::cli {

/// write_verified_pack (the file written, read back and checked, or removed
/// with an error); returns the "pack" report object.
nlohmann::json write_pack(const std::string& path, const PackPlan& plan, const Sequence& frames);

/// A cage animation loaded from `cager encode`'s output folder or a `.cager` file.
struct CageAnimation {
  Mesh cage;                 ///< reference cage
  Eigen::MatrixXd cages;     ///< m by 3T unknowns
  CoordinatesOptions coords;
  double fps = 24.0, start_frame = 0.0;
  std::vector<double> frame_times;  ///< an encode folder's uneven MDD frame times (else empty)
  Index corrected_points = 0;       ///< the encoded mesh's points with coordinate corrections
};
/// An encode folder is read by read_encode_folder (checked against its manifest).
CageAnimation load_cage_animation(const std::string& anim, Warnings& warnings);

void add_codec_commands(CLI::App& app, GlobalOptions& global);

}  // namespace cager::cli
