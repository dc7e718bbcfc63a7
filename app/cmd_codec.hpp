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

/// The `.cager` file `encode --pack` writes, chosen and packed in memory.
struct PackPlan {
  CagerArchive archive;
  PackOptions options;          ///< bits, levels and row steps chosen
  SequenceMeasures measures;    ///< of the quantised cages against the input frames
  std::string bytes;            ///< the file
  double pack_ms = 0;
  double encode_l2_mean = 0;    ///< mean L2 of the fit, before quantisation
  bool searched = false;        ///< bits were chosen against the 1% budget (bits = 0)
  bool within_budget = true;    ///< quantisation adds under 1% to the mean L2
};

/// Chooses the quantisation of an encode result (bits = 0: the fewest bits,
/// then the fewest levels, that add under 1% to the mean L2, measured against
/// the input frames) and packs it in memory. Writes nothing.
PackPlan plan_pack(const EncodeResult& result, const Mesh& mesh, const Mesh& cage, const Sequence& frames,
                   const CoordinatesOptions& coords, Index reference_frame, int bits);

/// The warning for a plan whose bit search missed the 1% budget ("" if none).
std::string pack_budget_warning(const PackPlan& plan);

/// Writes the plan's file to `path`, then reads it back from the disk and
/// checks it gives back what was packed (reference points and cage to the
/// bit, triangles, parameters, the quantised cages) and that the frames it
/// decodes to are within the measured error; otherwise removes the file and
/// throws. Returns the "pack" report object.
nlohmann::json write_pack(const std::string& path, const PackPlan& plan, const Sequence& frames);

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
