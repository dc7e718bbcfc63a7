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

std::string file_fnv1a64(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading");
  std::uint64_t h = 14695981039346656037ull;
  char buffer[1 << 16];
  while (in) {
    in.read(buffer, sizeof buffer);
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      h ^= static_cast<unsigned char>(buffer[i]);
      h *= 1099511628211ull;
    }
  }
  if (in.bad()) throw IoError(path + ": read failed");
  return fmt::format("{:016x}", h);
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

bool is_encode_folder(const std::string& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::is_regular_file(fs::path(dir) / "report.json", ec);
}

namespace {

/// The integer field `key` of report.json (FormatError naming the file and field).
Index report_int(const nlohmann::json& report, const std::string& report_path, const char* key) {
  if (!report.contains(key) || !report[key].is_number_integer())
    throw FormatError(report_path, std::string("field `") + key + "` must be an integer" +
                                       (report.contains(key) ? ", got " + report[key].dump() : " (missing)"));
  return report[key].get<Index>();
}

}  // namespace

EncodeFolder read_encode_folder(const std::string& dir, Warnings& warnings) {
  EncodeFolder f;
  f.dir = dir;
  const std::string report_path = (fs::path(dir) / "report.json").string();
  {
    std::ifstream in(report_path);
    if (!in) throw IoError(report_path + ": cannot open (is " + dir + " a `cager encode` output folder?)");
    f.report = nlohmann::json::parse(in, nullptr, false);
  }
  const nlohmann::json& r = f.report;
  if (r.is_discarded() || !r.is_object()) throw FormatError(report_path, "not valid JSON (not a cager encode report)");
  if (!r.contains("coords")) throw FormatError(report_path, "not a cager encode report: no field `coords`");
  if (!r["coords"].is_string())
    throw FormatError(report_path, "field `coords` must be a string (mvc, green, harmonic or a W.npy path), got " +
                                       r["coords"].dump());
  f.coords = r["coords"].get<std::string>();
  f.user_weights = f.coords.size() > 4 && f.coords.substr(f.coords.size() - 4) == ".npy";
  if (!f.user_weights) {
    try {
      f.coordinates.system = parse_coordinate_system(f.coords);
    } catch (const Error& e) {
      throw FormatError(report_path, "field `coords`: " + std::string(e.what()));
    }
  }
  if (r.contains("hc_resolution")) f.coordinates.harmonic.resolution = static_cast<int>(report_int(r, report_path, "hc_resolution"));

  // The manifest: the files the run that wrote report.json wrote.
  const char* const known[] = {"cage.obj", "cages.pc2", "unknowns.npy"};
  auto path_of = [&](const std::string& name) { return (fs::path(dir) / name).string(); };
  std::error_code ec;
  f.manifest = r.contains("format_version");
  if (f.manifest) {
    const Index version = report_int(r, report_path, "format_version");
    if (version > kEncodeFolderVersion || version < 1)
      throw FormatError(report_path, "field `format_version` is " + std::to_string(version) +
                                         "; this cager reads version " + std::to_string(kEncodeFolderVersion));
    if (!r.contains("files") || !r["files"].is_object())
      throw FormatError(report_path, "field `files` (the files the run wrote) must be an object");
    const nlohmann::json& files = r["files"];
    for (const char* name : {"cage.obj", "cages.pc2"})
      if (!files.contains(name)) throw FormatError(report_path, std::string("field `files` does not list ") + name);
    for (const auto& [name, entry] : files.items()) {
      const std::string path = path_of(name);
      if (!entry.is_object() || !entry.contains("bytes") || !entry["bytes"].is_number_unsigned() ||
          !entry.contains("fnv1a64") || !entry["fnv1a64"].is_string())
        throw FormatError(report_path, "field `files." + name + "` must be {\"bytes\": N, \"fnv1a64\": \"hex\"}");
      if (!fs::is_regular_file(path, ec))
        throw IoError(path + ": missing (listed in " + report_path + " `files`)");
      const auto bytes = fs::file_size(path);
      const std::string hash = file_fnv1a64(path);
      const auto want_bytes = entry["bytes"].get<std::uintmax_t>();
      const std::string want_hash = entry["fnv1a64"].get<std::string>();
      if (bytes != want_bytes || hash != want_hash)
        throw InvalidInputError(fmt::format(
            "{}: not the file the run that wrote {} wrote (`files.{}`: {} bytes, fnv1a64 {}; found {} bytes, "
            "fnv1a64 {}): changed since, or written by another run; encode again",
            path, report_path, name, want_bytes, want_hash, bytes, hash));
    }
    for (const char* name : known)
      if (fs::exists(path_of(name), ec) && !files.contains(name))
        throw InvalidInputError(path_of(name) + ": not written by the run that wrote " + report_path +
                                " (not in its `files`): a stale file of an earlier run? Remove it or encode again");
  } else {
    warnings.warn(report_path + " has no file manifest (`format_version`, `files`; written by an older cager): "
                  "the folder's files are checked by their shapes only");
  }

  if (r.contains("frame_times")) {
    const nlohmann::json& t = r["frame_times"];
    if (!t.is_array() || !std::all_of(t.begin(), t.end(), [](const nlohmann::json& x) { return x.is_number(); }))
      throw FormatError(report_path, "field `frame_times` must be an array of numbers (seconds)");
    for (const auto& x : t) f.frame_times.push_back(x.get<double>());
  }
  f.cage = read_cage(path_of("cage.obj"));
  f.vertices = read_pc2(path_of("cages.pc2"));
  const bool has_unknowns = f.manifest ? r["files"].contains("unknowns.npy") : fs::exists(path_of("unknowns.npy"), ec);
  if (has_unknowns) f.unknowns = read_npy(path_of("unknowns.npy"));

  // Shapes against the report.
  const Index cage_vertices = report_int(r, report_path, "cage_vertices");
  const Index frames = report_int(r, report_path, "frames");
  const Index unknowns = report_int(r, report_path, "unknowns");
  if (f.cage.V.rows() != cage_vertices)
    throw InvalidInputError(fmt::format("{}: {} vertices, but {} says `cage_vertices` {}", path_of("cage.obj"),
                                        f.cage.V.rows(), report_path, cage_vertices));
  if (f.vertices.points() != cage_vertices || f.vertices.frames() != frames)
    throw InvalidInputError(fmt::format("{}: {} points by {} frames, but {} says `cage_vertices` {}, `frames` {}",
                                        path_of("cages.pc2"), f.vertices.points(), f.vertices.frames(),
                                        report_path, cage_vertices, frames));
  if (f.unknowns && (f.unknowns->rows() != unknowns || f.unknowns->cols() != 3 * frames))
    throw InvalidInputError(fmt::format("{}: {} by {}, but {} says `unknowns` {}, `frames` {} (expected {} by {})",
                                        path_of("unknowns.npy"), f.unknowns->rows(), f.unknowns->cols(),
                                        report_path, unknowns, frames, unknowns, 3 * frames));
  if (!f.frame_times.empty() && static_cast<Index>(f.frame_times.size()) != frames)
    throw FormatError(report_path, fmt::format("field `frame_times` has {} times, but `frames` is {}",
                                               f.frame_times.size(), frames));
  if (!f.unknowns && unknowns != cage_vertices)
    throw InvalidInputError(fmt::format("{}: missing: {} says `unknowns` {} (more than the {} cage vertices)",
                                        path_of("unknowns.npy"), report_path, unknowns, cage_vertices));
  return f;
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
