#pragma once
// Reading and checking the inputs the subcommands share.

#include <cager/coordinates/coordinates.hpp>
#include <cager/io/encode_folder.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/mesh.hpp>

#include "cli_common.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace cager::cli {

/// `--coords mvc|green|harmonic|W.npy` resolved: the system (a .npy file means
/// user weights over the cage vertices) and the weights if given.
struct CoordsChoice {
  CoordinatesOptions options;
  std::optional<Eigen::MatrixXd> weights;
  std::string name;  ///< as reported: "mvc", "green", "harmonic" or the .npy path
};
/// Errors name the option (`--coords`, `--hc-resolution`) or the weights file;
/// weights must be finite.
CoordsChoice parse_coords(const std::string& spec, int hc_resolution);

/// User weights (`--coords W.npy`) against what they weigh: InvalidInputError
/// naming the file unless they are `points` (of `points_source`) by
/// `cage_vertices` (of `cage_source`).
void check_weights_shape(const CoordsChoice& c, Index points, const std::string& points_source,
                         Index cage_vertices, const std::string& cage_source);

/// Reads an OBJ cage and checks it (closed, consistently outward oriented).
Mesh read_cage(const std::string& path);

/// Reads a mesh: an OBJ, or the triangles and first baked frame of a glTF
/// file's mesh (`.gltf`/`.glb`). A mesh without vertices is an
/// InvalidInputError naming the file.
Mesh read_mesh(const std::string& path);

/// Reads a sequence (glTF baked as `read` says) and checks it against the
/// mesh's vertex count.
Sequence read_frames_for(const std::string& frames, const Mesh& mesh, const std::string& mesh_path,
                         const SequenceReadOptions& read = {});

/// The frame times of an MDD file (`.mdd`, any case) when they are not the
/// even steps (start_frame + t) / fps that `seq` (read from it) carries;
/// empty otherwise, and for every other container.
std::vector<double> uneven_frame_times(const std::string& frames, const Sequence& seq);

/// Writes `seq` as write_sequence does, except that an MDD output with
/// `frame_times` (one per frame) stores those times.
void write_sequence_timed(const std::string& path, const Sequence& seq, IndexMatrixCRef F,
                          const std::vector<double>& frame_times);

/// `--reference K`: the frame whose points the cage encloses.
void check_reference(Index reference, const Sequence& seq);

/// The manifest fields of report.json for the files of one encode run, each
/// given by its name in the folder and the path it was written to:
/// `format` ("cager-encode"), `format_version`, `files` (name: {bytes,
/// fnv1a64}), `cage_fnv1a64`, and the timing `fps`, `start_frame`.
nlohmann::json encode_manifest(const std::vector<std::pair<std::string, std::string>>& files,
                               double fps, double start_frame);

/// read_encode_folder (cager/io/encode_folder.hpp), its warning raised
/// through `warnings` (an error under --strict).
EncodeFolder read_encode_folder(const std::string& dir, Warnings& warnings);

/// Checks a user-given cage against the encode folder's: same vertices (to
/// 1e-9 of the cage's diagonal) and faces; else InvalidInputError naming both.
void check_same_cage(const Mesh& cage, const std::string& cage_path, const EncodeFolder& folder);

}  // namespace cager::cli
