#include "inputs.hpp"

#include <cager/errors.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/mdd.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>

namespace cager::cli {

namespace fs = std::filesystem;

CoordsChoice parse_coords(const std::string& spec, int hc_resolution) {
  CoordsChoice c;
  c.name = spec;
  c.options.harmonic.resolution = hc_resolution;
  if (spec.size() > 4 && spec.substr(spec.size() - 4) == ".npy") {
    c.options.system = CoordinateSystem::mvc;  // user weights over the cage vertices
    c.weights = read_npy(spec);
    if (!c.weights->allFinite()) {
      Index row = 0, col = 0;
      (!c.weights->array().isFinite()).cast<int>().maxCoeff(&row, &col);
      throw InvalidInputError(fmt::format("--coords {}: the weights have a NaN or infinite entry (row {}, column {})",
                                          spec, row, col));
    }
  } else {
    try {
      c.options.system = parse_coordinate_system(spec);
    } catch (const InvalidInputError& e) {
      throw InvalidInputError("--coords " + spec + ": " + e.what() + ", or a weights file W.npy");
    }
    if (c.options.system == CoordinateSystem::harmonic && (hc_resolution < 4 || hc_resolution > 4096))
      throw InvalidInputError("--hc-resolution " + std::to_string(hc_resolution) + ": must be in [4, 4096]");
  }
  return c;
}

void check_weights_shape(const CoordsChoice& c, Index points, const std::string& points_source,
                         Index cage_vertices, const std::string& cage_source) {
  if (!c.weights) return;
  if (c.weights->rows() != points || c.weights->cols() != cage_vertices)
    throw InvalidInputError(fmt::format("--coords {}: the weights are {} by {}, expected {} by {} (one row per "
                                        "point of {}, one column per vertex of {})",
                                        c.name, c.weights->rows(), c.weights->cols(), points, cage_vertices,
                                        points_source, cage_source));
}

Mesh read_cage(const std::string& path) {
  Mesh cage = read_obj(path);
  require_valid_cage(cage.V, cage.F, path);
  return cage;
}

Mesh read_mesh(const std::string& path) {
  Mesh mesh = is_gltf_path(path) ? read_gltf(path, {.frames = 1}).mesh : read_obj(path);
  if (mesh.V.rows() == 0) throw InvalidInputError(path + ": the mesh has no vertices");
  return mesh;
}

Sequence read_frames_for(const std::string& frames, const Mesh& mesh, const std::string& mesh_path,
                         const SequenceReadOptions& read) {
  Sequence seq = read_sequence(frames, read);
  if (seq.points() != mesh.V.rows())
    throw InvalidInputError(frames + ": " + std::to_string(seq.points()) + " points per frame, but " +
                            mesh_path + " has " + std::to_string(mesh.V.rows()) + " vertices");
  return seq;
}

namespace {
bool is_mdd_path(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".mdd";
}
}  // namespace

std::vector<double> uneven_frame_times(const std::string& frames, const Sequence& seq) {
  if (!is_mdd_path(frames)) return {};
  std::vector<double> times = read_mdd_with_times(frames).times;
  for (std::size_t t = 0; t < times.size(); ++t) {
    const double even = (seq.start_frame + static_cast<double>(t)) / seq.fps;
    if (std::abs(times[t] - even) > 1e-6 * std::max(1.0, std::abs(even))) return times;
  }
  return {};
}

void write_sequence_timed(const std::string& path, const Sequence& seq, IndexMatrixCRef F,
                          const std::vector<double>& frame_times) {
  if (is_mdd_path(path) && !frame_times.empty() && static_cast<Index>(frame_times.size()) == seq.frames())
    return write_mdd_with_times(path, seq.X, frame_times);
  write_sequence(path, seq, F);
}

void check_reference(Index reference, const Sequence& seq) {
  if (reference < 0 || reference >= seq.frames())
    throw InvalidInputError("--reference " + std::to_string(reference) + " is out of range: the sequence has " +
                            std::to_string(seq.frames()) + " frames");
}

nlohmann::json encode_manifest(const std::vector<std::pair<std::string, std::string>>& files,
                               double fps, double start_frame) {
  nlohmann::json j;
  j["format"] = "cager-encode";
  j["format_version"] = kEncodeFolderVersion;
  nlohmann::json list = nlohmann::json::object();
  for (const auto& [name, path] : files) {
    list[name] = {{"bytes", fs::file_size(path)}, {"fnv1a64", file_fnv1a64(path)}};
    if (name == "cage.obj") j["cage_fnv1a64"] = list[name]["fnv1a64"];
  }
  j["files"] = list;
  j["fps"] = fps;
  j["start_frame"] = start_frame;
  return j;
}

EncodeFolder read_encode_folder(const std::string& dir, Warnings& warnings) {
  return cager::read_encode_folder(dir, {.warning = [&warnings](const std::string& w) { warnings.warn(w); }});
}

void check_same_cage(const Mesh& cage, const std::string& cage_path, const EncodeFolder& folder) {
  const std::string theirs = (fs::path(folder.dir) / "cage.obj").string();
  if (cage.V.rows() != folder.cage.V.rows() || cage.F.rows() != folder.cage.F.rows())
    throw InvalidInputError(fmt::format("--cage {}: {} vertices and {} faces, but {} (the cage {} was encoded "
                                        "against) has {} and {}", cage_path, cage.V.rows(), cage.F.rows(), theirs,
                                        folder.dir, folder.cage.V.rows(), folder.cage.F.rows()));
  if (cage.F != folder.cage.F)
    throw InvalidInputError("--cage " + cage_path + ": its faces differ from those of " + theirs +
                            " (the cage " + folder.dir + " was encoded against)");
  const double diag = (folder.cage.V.colwise().maxCoeff() - folder.cage.V.colwise().minCoeff()).norm();
  Index worst = 0;
  const double moved = (cage.V - folder.cage.V).rowwise().norm().maxCoeff(&worst);
  if (moved > 1e-9 * std::max(diag, 1e-300))
    throw InvalidInputError(fmt::format("--cage {}: vertex {} is {:.3g} away from that of {} (the cage {} was "
                                        "encoded against)", cage_path, worst, moved, theirs, folder.dir));
}

}  // namespace cager::cli
