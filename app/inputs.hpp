#pragma once
// Reading and checking the inputs the subcommands share.

#include <cager/coordinates/coordinates.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/mesh.hpp>

#include <optional>
#include <string>

namespace cager::cli {

/// `--coords mvc|green|harmonic|W.npy` resolved: the system (a .npy file means
/// user weights over the cage vertices) and the weights if given.
struct CoordsChoice {
  CoordinatesOptions options;
  std::optional<Eigen::MatrixXd> weights;
  std::string name;  ///< as reported: "mvc", "green", "harmonic" or the .npy path
};
CoordsChoice parse_coords(const std::string& spec, int hc_resolution);

/// Reads an OBJ cage and checks it (closed, consistently outward oriented).
Mesh read_cage(const std::string& path);

/// Reads a mesh: an OBJ, or the triangles and first baked frame of a glTF
/// file's mesh (`.gltf`/`.glb`).
Mesh read_mesh(const std::string& path);

/// Reads a sequence (glTF baked as `read` says) and checks it against the
/// mesh's vertex count.
Sequence read_frames_for(const std::string& frames, const Mesh& mesh, const std::string& mesh_path,
                         const SequenceReadOptions& read = {});

/// `--reference K`: the frame whose points the cage encloses.
void check_reference(Index reference, const Sequence& seq);

}  // namespace cager::cli
