#pragma once
// The applications of a cage animation: `.cager` packing, unpacking, info, and
// animation transfer.

#include "cli_common.hpp"

#include <cager/codec/cager_file.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace cager::cli {

/// Packs an encode result into `path`, measures what quantisation adds to the
/// error against the input frames, and returns the "pack" report object.
nlohmann::json pack_encode_result(const std::string& path, const EncodeResult& result,
                                  const Mesh& mesh, const Mesh& cage, const Sequence& frames,
                                  const CoordinatesOptions& coords, Index reference_frame, int bits);

/// A cage animation loaded from `cager encode`'s output folder or a `.cager` file.
struct CageAnimation {
  Mesh cage;                 ///< reference cage
  Eigen::MatrixXd cages;     ///< m by 3T unknowns
  CoordinatesOptions coords;
  double fps = 24.0, start_frame = 0.0;
  std::vector<double> frame_times;  ///< an encode folder's uneven MDD frame times (else empty)
};
/// An encode folder is read by read_encode_folder (checked against its manifest).
CageAnimation load_cage_animation(const std::string& anim, Warnings& warnings);

void add_codec_commands(CLI::App& app, GlobalOptions& global);

}  // namespace cager::cli
