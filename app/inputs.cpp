#include "inputs.hpp"

#include <cager/errors.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/sequence_io.hpp>

namespace cager::cli {

CoordsChoice parse_coords(const std::string& spec, int hc_resolution) {
  CoordsChoice c;
  c.name = spec;
  c.options.hc_resolution = hc_resolution;
  if (spec.size() > 4 && spec.substr(spec.size() - 4) == ".npy") {
    c.options.system = CoordinateSystem::mvc;  // user weights over the cage vertices
    c.weights = read_npy(spec);
  } else {
    c.options.system = parse_coordinate_system(spec);
  }
  return c;
}

Mesh read_cage(const std::string& path) {
  Mesh cage = read_obj(path);
  require_valid_cage(cage.V, cage.F, path);
  return cage;
}

Mesh read_mesh(const std::string& path) {
  if (is_gltf_path(path)) return read_gltf(path, {.frames = 1}).mesh;
  return read_obj(path);
}

Sequence read_frames_for(const std::string& frames, const Mesh& mesh, const std::string& mesh_path,
                         const SequenceReadOptions& read) {
  Sequence seq = read_sequence(frames, read);
  if (seq.points() != mesh.V.rows())
    throw InvalidInputError(frames + ": " + std::to_string(seq.points()) + " points per frame, but " +
                            mesh_path + " has " + std::to_string(mesh.V.rows()) + " vertices");
  return seq;
}

void check_reference(Index reference, const Sequence& seq) {
  if (reference < 0 || reference >= seq.frames())
    throw InvalidInputError("--reference " + std::to_string(reference) + " is out of range: the sequence has " +
                            std::to_string(seq.frames()) + " frames");
}

}  // namespace cager::cli
