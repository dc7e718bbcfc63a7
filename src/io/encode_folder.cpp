#include <cager/io/encode_folder.hpp>

#include <cager/errors.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include <nlohmann/json.hpp>

#include "internal/atomic_file.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace cager {

namespace fs = std::filesystem;

namespace {

void put(std::string& s, const std::string& v) { s += v; }
void put(std::string& s, const char* v) { s += v; }
template <typename T>
void put(std::string& s, T v) {
  s += std::to_string(v);
}

/// The pieces of a message, numbers as std::to_string writes them.
template <typename... Pieces>
std::string cat(const Pieces&... pieces) {
  std::string s;
  (put(s, pieces), ...);
  return s;
}

}  // namespace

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
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

void write_corrections_json(const std::string& path, const CoordinateCorrections& c, Index points, Index unknowns) {
  check_corrections(c, points, unknowns, path);
  nlohmann::json rows = nlohmann::json::array();
  for (Index k = 0; k < c.size(); ++k) {
    nlohmann::json columns = nlohmann::json::array(), values = nlohmann::json::array();
    for (Index e = c.offsets(k); e < c.offsets(k + 1); ++e) {
      columns.push_back(c.columns(e));
      values.push_back(c.values(e));  // a float: printed to read back the same float
    }
    rows.push_back({c.points(k), std::move(columns), std::move(values)});
  }
  const nlohmann::json j = {{"format", "cager-corrections"}, {"version", 1}, {"points", points},
                            {"unknowns", unknowns}, {"rows", std::move(rows)}};
  internal::write_file_atomic(path, j.dump() + "\n");
}

CoordinateCorrections read_corrections_json(const std::string& path, Index points, Index unknowns) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != "cager-corrections")
    throw FormatError(path, "not a cager corrections file (JSON with \"format\": \"cager-corrections\")");
  if (!j.contains("version") || j["version"] != 1) throw FormatError(path, "field `version`: this cager reads version 1");
  for (const char* key : {"points", "unknowns"})
    if (!j.contains(key) || !j[key].is_number_integer())
      throw FormatError(path, std::string("field `") + key + "` must be an integer");
  if (j["points"].get<Index>() != points || j["unknowns"].get<Index>() != unknowns)
    throw FormatError(path, cat("corrections of ", j["points"].get<Index>(), " points by ", j["unknowns"].get<Index>(),
                                " unknowns, but the encode has ", points, " by ", unknowns));
  if (!j.contains("rows") || !j["rows"].is_array()) throw FormatError(path, "field `rows` must be an array");
  std::vector<int> pts, offsets{0}, columns;
  std::vector<float> values;
  std::size_t row = 0;
  for (const nlohmann::json& r : j["rows"]) {
    const std::string where = cat("rows[", row++, "]");
    if (!r.is_array() || r.size() != 3 || !r[0].is_number_integer() || !r[1].is_array() || !r[2].is_array() ||
        r[1].size() != r[2].size())
      throw FormatError(path, where + " must be [point, [columns...], [values...]] with one value per column");
    pts.push_back(r[0].get<int>());
    for (const nlohmann::json& c : r[1]) {
      if (!c.is_number_integer()) throw FormatError(path, where + ": a column is not an integer");
      columns.push_back(c.get<int>());
    }
    for (const nlohmann::json& v : r[2]) {
      if (!v.is_number()) throw FormatError(path, where + ": a value is not a number");
      values.push_back(v.get<float>());
    }
    offsets.push_back(static_cast<int>(columns.size()));
  }
  CoordinateCorrections c;
  c.points = Eigen::Map<Eigen::VectorXi>(pts.data(), static_cast<Index>(pts.size()));
  c.offsets = Eigen::Map<Eigen::VectorXi>(offsets.data(), static_cast<Index>(offsets.size()));
  c.columns = Eigen::Map<Eigen::VectorXi>(columns.data(), static_cast<Index>(columns.size()));
  c.values = Eigen::Map<Eigen::VectorXf>(values.data(), static_cast<Index>(values.size()));
  try {
    check_corrections(c, points, unknowns, path);
  } catch (const InvalidInputError& e) {
    throw FormatError(path, e.what());
  }
  return c;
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

/// The manifest: the files the run that wrote report.json wrote (sets f.manifest).
void check_manifest(const nlohmann::json& r, const std::string& report_path, const std::string& dir,
                    const EncodeFolderOptions& options, EncodeFolder& f) {
  const char* const known[] = {"cage.obj", "cages.pc2", "unknowns.npy", "corrections.json"};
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
        throw InvalidInputError(cat(path, ": not the file the run that wrote ", report_path, " wrote (`files.", name,
                                    "`: ", want_bytes, " bytes, fnv1a64 ", want_hash, "; found ", bytes,
                                    " bytes, fnv1a64 ", hash, "): changed since, or written by another run; "
                                    "encode again"));
    }
    for (const char* name : known)
      if (fs::exists(path_of(name), ec) && !files.contains(name))
        throw InvalidInputError(path_of(name) + ": not written by the run that wrote " + report_path +
                                " (not in its `files`): a stale file of an earlier run? Remove it or encode again");
  } else {
    if (options.warning)
      options.warning(report_path + " has no file manifest (`format_version`, `files`; written by an older "
                      "cager): the folder's files are checked by their shapes only");
  }

}

/// Shapes against the report.
void check_shapes(const nlohmann::json& r, const std::string& report_path, const EncodeFolder& f) {
  auto path_of = [&](const std::string& name) { return (fs::path(f.dir) / name).string(); };
  const Index cage_vertices = report_int(r, report_path, "cage_vertices");
  const Index frames = report_int(r, report_path, "frames");
  const Index unknowns = report_int(r, report_path, "unknowns");
  if (f.cage.V.rows() != cage_vertices)
    throw InvalidInputError(cat(path_of("cage.obj"), ": ", f.cage.V.rows(), " vertices, but ", report_path,
                                " says `cage_vertices` ", cage_vertices));
  if (f.vertices.points() != cage_vertices || f.vertices.frames() != frames)
    throw InvalidInputError(cat(path_of("cages.pc2"), ": ", f.vertices.points(), " points by ", f.vertices.frames(),
                                " frames, but ", report_path, " says `cage_vertices` ", cage_vertices, ", `frames` ",
                                frames));
  if (f.unknowns && (f.unknowns->rows() != unknowns || f.unknowns->cols() != 3 * frames))
    throw InvalidInputError(cat(path_of("unknowns.npy"), ": ", f.unknowns->rows(), " by ", f.unknowns->cols(),
                                ", but ", report_path, " says `unknowns` ", unknowns, ", `frames` ", frames,
                                " (expected ", unknowns, " by ", 3 * frames, ")"));
  if (!f.frame_times.empty() && static_cast<Index>(f.frame_times.size()) != frames)
    throw FormatError(report_path, cat("field `frame_times` has ", f.frame_times.size(), " times, but `frames` is ",
                                       frames));
  if (!f.unknowns && unknowns != cage_vertices)
    throw InvalidInputError(cat(path_of("unknowns.npy"), ": missing: ", report_path, " says `unknowns` ", unknowns,
                                " (more than the ", cage_vertices, " cage vertices)"));
}

}  // namespace

EncodeFolder read_encode_folder(const std::string& dir, const EncodeFolderOptions& options) {
  EncodeFolder f;
  f.dir = dir;
  nlohmann::json report;
  const std::string report_path = (fs::path(dir) / "report.json").string();
  {
    std::ifstream in(report_path);
    if (!in) throw IoError(report_path + ": cannot open (is " + dir + " a `cager encode` output folder?)");
    report = nlohmann::json::parse(in, nullptr, false);
  }
  const nlohmann::json& r = report;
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

  check_manifest(r, report_path, dir, options, f);

  if (r.contains("frame_times")) {
    const nlohmann::json& t = r["frame_times"];
    if (!t.is_array() || !std::all_of(t.begin(), t.end(), [](const nlohmann::json& x) { return x.is_number(); }))
      throw FormatError(report_path, "field `frame_times` must be an array of numbers (seconds)");
    for (const auto& x : t) f.frame_times.push_back(x.get<double>());
  }
  auto path_of = [&](const std::string& name) { return (fs::path(dir) / name).string(); };
  std::error_code ec;
  f.cage = read_obj(path_of("cage.obj"));
  require_valid_cage(f.cage.V, f.cage.F, path_of("cage.obj"));
  f.vertices = read_pc2(path_of("cages.pc2"));
  const bool has_unknowns = f.manifest ? r["files"].contains("unknowns.npy") : fs::exists(path_of("unknowns.npy"), ec);
  if (has_unknowns) f.unknowns = read_npy(path_of("unknowns.npy"));

  check_shapes(r, report_path, f);
  const bool has_corrections =
      f.manifest ? r["files"].contains("corrections.json") : fs::exists(path_of("corrections.json"), ec);
  if (has_corrections) {
    if (!r.contains("points") || !r["points"].is_number_integer())
      throw FormatError(report_path, "field `points` must be an integer (the folder has corrections.json)");
    f.corrections = read_corrections_json(path_of("corrections.json"), r["points"].get<Index>(),
                                          report_int(r, report_path, "unknowns"));
  }
  return f;
}

}  // namespace cager
