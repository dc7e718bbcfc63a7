#include "cmd_report.hpp"

#include "commands.hpp"
#include "inputs.hpp"

#include <cager/codec/cager_file.hpp>
#include <cager/codec/decoder.hpp>
#include <cager/errors.hpp>
#include <cager/noise.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>

namespace cager::cli {

namespace fs = std::filesystem;

namespace {

/// The one place this command reads an encode folder.
EncodeFolder load_encode_folder(const std::string& dir, Warnings& warnings) {
  return read_encode_folder(dir, warnings);
}

std::string input_path(const nlohmann::json& report, const char* key, const std::string& given,
                       const std::string& dir, const char* option) {
  if (!given.empty()) return given;
  const std::string report_path = (fs::path(dir) / "report.json").string();
  if (!report.contains("inputs") || !report["inputs"].contains(key) || !report["inputs"][key].is_string())
    throw InvalidInputError(report_path + ": no `inputs." + key + "`: give " + option);
  const std::string path = report["inputs"][key].get<std::string>();
  if (!fs::exists(path))
    throw InvalidInputError(report_path + ": the input " + key + " " + path + " (`inputs." + key +
                            "`, as given to encode where it ran) is not there: give " + option);
  return path;
}

std::string dataset_name(const std::string& mesh_path) {
  std::string name = fs::path(mesh_path).parent_path().filename().string();
  return name.empty() ? fs::path(mesh_path).stem().string() : name;
}

ReportScene encode_folder_scene(const ReportCommandOptions& o, Warnings& warnings, nlohmann::json& timings) {
  auto t0 = std::chrono::steady_clock::now();
  const EncodeFolder f = load_encode_folder(o.input, warnings);
  const nlohmann::json r = read_json((fs::path(o.input) / "report.json").string());  // checked by the read above
  const std::string mesh_path = input_path(r, "mesh", o.mesh, o.input, "--mesh");
  const std::string frames_path = input_path(r, "frames", o.frames, o.input, "--frames");
  const Mesh mesh = read_mesh(mesh_path);
  SequenceReadOptions read;
  if (r.contains("fps") && r["fps"].is_number()) read.gltf_fps = r["fps"].get<double>();
  Sequence seq = read_frames_for(frames_path, mesh, mesh_path, read);
  if (seq.frames() != f.vertices.frames())
    throw InvalidInputError(fmt::format("{}: {} frames, but the cages of {} have {}", frames_path, seq.frames(),
                                        o.input, f.vertices.frames()));
  const Index reference = r.value("reference_frame", Index{0});
  check_reference(reference, seq);
  ReportScene s;
  // The frames as encode saw them: the reference frame as the mesh's doubles
  // when it is their float32 rounding, and a noisy encode's noise again
  // (the same seed), so the error is what encode measured.
  use_exact_reference(seq, mesh.V, reference);
  if (r.contains("noise") && r["noise"].is_object()) {
    const double sigma = r["noise"].value("sigma", 0.0);
    const unsigned seed = r["noise"].value("seed", 1u);
    seq = add_noise(seq, sigma, seed, reference);
    s.notes.push_back(fmt::format("Encoded with noise {:g} (seed {}): the error is against the noisy input, as "
                                  "encoded.", sigma, seed));
  }
  timings["read_ms"] = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  // As `cager decode` does: the coordinates of the reference points once,
  // then every frame in one product.
  const Eigen::MatrixXd P_R = seq.frame(reference);
  std::optional<FrameDecoder> decoder;
  if (f.user_weights) {
    const CoordsChoice c = parse_coords(f.coords, f.coordinates.harmonic.resolution);
    check_weights_shape(c, seq.points(), frames_path, f.cage.V.rows(), o.input + "/cage.obj");
    Eigen::MatrixXd F = *c.weights;
    add_corrections(f.corrections, F);
    decoder = make_frame_decoder(F, f.cage.V);
  } else {
    decoder = make_frame_decoder(P_R, f.cage.V, f.cage.F, f.coordinates, f.corrections);
  }
  if (decoder->points() != seq.points())
    throw InvalidInputError(fmt::format("{}: {} points, but {} has {}", o.input, decoder->points(), mesh_path,
                                        seq.points()));
  s.decoded = decode_frames(*decoder, f.cages());
  timings["decode_ms"] = ms_since(t0);
  s.original = std::move(seq.X);
  s.faces = mesh.F;
  s.cage_faces = f.cage.F;
  s.cage_vertices = f.vertices.X;
  s.diagonal = r.value("diagonal", 0.0);
  s.fps = f.vertices.fps;
  s.start_frame = f.vertices.start_frame;
  s.report = r;
  s.title = fmt::format("{}, {} coordinates, {}:{}", dataset_name(mesh_path), f.coords, r.value("solver", std::string("?")),
                        r.contains("regularization") ? r["regularization"].value("kind", std::string("?")) : "?");
  s.source = fs::absolute(o.input).string() + " (inputs " + mesh_path + ", " + frames_path + ")";
  return s;
}

ReportScene cager_file_scene(const ReportCommandOptions& o, nlohmann::json& timings) {
  auto t0 = std::chrono::steady_clock::now();
  const CagerArchive a = read_cager_file(o.input);
  ReportScene s;
  if (!o.frames.empty()) {
    const Mesh ref{a.reference_points, a.reference_faces};
    s.original = read_frames_for(o.frames, ref, o.input).X;
    if (s.original.cols() != a.cages.cols())
      throw InvalidInputError(fmt::format("{}: {} frames, but {} has {}", o.frames, s.original.cols() / 3, o.input,
                                          a.cages.cols() / 3));
  } else {
    s.notes.push_back("A .cager file holds no input frames: the decoded animation only (give --frames for the error).");
  }
  timings["read_ms"] = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  const FrameDecoder decoder =
      make_frame_decoder(a.reference_points, a.cage_vertices, a.cage_faces, a.coordinates, a.corrections);
  s.decoded = decode_frames(decoder, a.cages);
  timings["decode_ms"] = ms_since(t0);
  s.faces = a.reference_faces;
  s.cage_faces = a.cage_faces;
  s.cage_vertices = a.cages.topRows(a.cage_vertices.rows());
  s.diagonal = bounding_box_diagonal(a.reference_points);
  s.fps = a.fps;
  s.start_frame = a.start_frame;
  s.report = {{"points", a.reference_points.rows()}, {"frames", a.cages.cols() / 3},
              {"cage_vertices", a.cage_vertices.rows()}, {"cage_faces", a.cage_faces.rows()},
              {"unknowns", a.cages.rows()}, {"coords", to_string(a.coordinates.system)},
              {"hc_resolution", a.coordinates.harmonic.resolution}, {"reference_frame", a.reference_frame},
              {"diagonal", s.diagonal}, {"file_bytes", fs::file_size(o.input)}};
  s.title = fs::path(o.input).filename().string() + ", " + to_string(a.coordinates.system) + " coordinates";
  s.source = fs::absolute(o.input).string() + (o.frames.empty() ? "" : " (input frames " + o.frames + ")");
  return s;
}

nlohmann::json write_page(ReportScene& scene, const std::string& out, double max_mb, nlohmann::json timings,
                          std::chrono::steady_clock::time_point start) {
  const auto t0 = std::chrono::steady_clock::now();
  ReportPage page = render_report_page(scene, {.max_mb = max_mb});
  const double render_ms = ms_since(t0);
  write_text(out, page.html);
  nlohmann::json info = page.info;
  info["path"] = out;
  info["timings_ms"] = timings;
  info["timings_ms"]["page_ms"] = render_ms;
  info["timings_ms"]["total_ms"] = ms_since(start);
  return info;
}

}  // namespace

nlohmann::json run_report(const ReportCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const auto start = std::chrono::steady_clock::now();
  require_report_viewer();
  Warnings warnings(global);
  const bool folder = fs::is_directory(o.input);
  if (!folder && fs::path(o.input).extension() != ".cager")
    throw InvalidInputError(o.input + ": neither an encode output folder nor a .cager file");
  if (folder && !is_encode_folder(o.input))
    throw InvalidInputError(o.input + ": not a `cager encode` output folder (no report.json)");
  if (!folder && !o.mesh.empty())
    throw InvalidInputError("--mesh: a .cager file carries its own mesh (give --frames for the input frames)");
  const std::string out = !o.out.empty() ? o.out
                          : folder       ? (fs::path(o.input) / "report.html").string()
                                         : fs::path(o.input).replace_extension(".html").string();
  if (fs::path(out).extension() != ".html" && fs::path(out).extension() != ".htm")
    throw InvalidInputError("-o " + out + ": the page's name must end in .html");
  nlohmann::json timings = nlohmann::json::object();
  ReportScene scene = folder ? encode_folder_scene(o, warnings, timings) : cager_file_scene(o, timings);
  const nlohmann::json info = write_page(scene, out, o.max_mb, timings, start);
  say(global, fmt::format("cager report\n  {} frames of {} points ({} in the page, positions {}), cage of {} vertices\n"
                          "  read {:.0f} ms, decode {:.0f} ms, page {:.0f} ms, total {:.0f} ms\n  wrote {} ({:.2f} MB)\n",
                          info["frames"].get<Index>(), info["points"].get<Index>(), info["frames_in_page"].get<Index>(),
                          info["positions"].get<std::string>(), info["cage_vertices"].get<Index>(),
                          info["timings_ms"].value("read_ms", 0.0), info["timings_ms"].value("decode_ms", 0.0),
                          info["timings_ms"]["page_ms"].get<double>(), info["timings_ms"]["total_ms"].get<double>(),
                          out, static_cast<double>(info["bytes"].get<std::size_t>()) / 1e6));
  return info;
}

std::string write_run_report(const std::string& dir, const std::string& name, const Sequence& input,
                             const Mesh& mesh, const Mesh& cage, const EncodeResult& result,
                             const nlohmann::json& report) {
  if (!report_viewer_available()) return {};
  const auto start = std::chrono::steady_clock::now();
  ReportScene s;
  s.decoded.resize(input.points(), result.cages.cols());
  for (Index t = 0; t < input.frames(); ++t) s.decoded.middleCols(3 * t, 3) = result.W * result.cages.middleCols(3 * t, 3);
  s.original = input.X;
  s.faces = mesh.F;
  s.cage_faces = cage.F;
  s.cage_vertices = result.cages.topRows(cage.V.rows());
  s.diagonal = report.value("diagonal", 0.0);
  s.fps = input.fps;
  s.start_frame = input.start_frame;
  s.report = report;
  s.title = report.value("dataset", std::string()) + ", " + name;
  s.source = "cager compare: " + report.value("config", name);
  const std::string rel = "runs/" + name + ".html";
  make_directory((fs::path(dir) / "runs").string());
  write_page(s, (fs::path(dir) / rel).string(), ReportPageOptions{}.max_mb, nlohmann::json::object(), start);
  return rel;
}

void write_compare_index(const std::string& out, const nlohmann::json& compare, const GlobalOptions& global) {
  std::vector<IndexEntry> entries;
  for (const nlohmann::json& r : compare.value("settings", nlohmann::json::array()))
    entries.push_back({r.value("dataset", std::string()), r.value("config", std::string()),
                       r.value("report_html", std::string()), r});
  std::vector<std::string> svgs;
  for (const nlohmann::json& p : compare.value("plots", nlohmann::json::array()))
    if (p.is_string() && fs::exists(fs::path(out) / (p.get<std::string>() + ".svg")))
      svgs.push_back((fs::path(out) / (p.get<std::string>() + ".svg")).string());
  const std::string intro =
      "The solver x regularization grid of compare.json, each run's page one click away" +
      std::string(report_viewer_available() ? "" : " (none here: this build has no three.js, see cager report)") + ".";
  write_text(out + "/index.html", render_index_page("cager compare: " + compare.value("dataset", std::string()),
                                                    intro, entries, svgs));
  say(global, "  wrote " + out + "/index.html\n");
}

void write_runs_index(const std::string& out, const std::string& title, const GlobalOptions& global) {
  std::vector<std::string> dirs;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(out, ec); !ec && it != fs::recursive_directory_iterator(); ++it)
    if (it->is_regular_file() && it->path().filename() == "report.json") dirs.push_back(it->path().parent_path().string());
  std::sort(dirs.begin(), dirs.end());
  const bool viewer = report_viewer_available();
  std::vector<IndexEntry> entries;
  for (const std::string& d : dirs) {
    IndexEntry e;
    const std::string rel = fs::relative(d, out).generic_string();
    e.name = rel.substr(0, rel.find('/'));
    e.config = rel.find('/') == std::string::npos ? rel : rel.substr(rel.find('/') + 1);
    std::ifstream in(d + "/report.json");
    e.report = nlohmann::json::parse(in, nullptr, false);
    if (viewer) {
      GlobalOptions quiet = global;
      quiet.quiet = true;
      try {
        ReportCommandOptions r;
        r.input = d;
        r.out = d + "/report.html";
        run_report(r, quiet);
        e.href = rel + "/report.html";
      } catch (const Error& err) {
        say(global, fmt::format("  no report page for {}: {}\n", d, err.what()));
      }
    }
    entries.push_back(std::move(e));
  }
  std::vector<std::string> svgs;
  for (const auto& f : fs::directory_iterator(out, ec))
    if (f.path().extension() == ".svg") svgs.push_back(f.path().string());
  std::sort(svgs.begin(), svgs.end());
  write_text(out + "/index.html",
             render_index_page(title, std::string("Every encode of this run, each with its 3D page") +
                                          (viewer ? "." : " (none here: this build has no three.js, see cager report)."),
                               entries, svgs));
  say(global, "  wrote " + out + "/index.html\n");
}

void add_report_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<ReportCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report", "One self-contained HTML page: the animation, its cage and the error in 3D, the curves and tables");
  cmd->add_option("input", o->input, "A `cager encode` output folder, or a .cager file")->required();
  cmd->add_option("-o,--out", o->out, "The page (default: DIR/report.html, or NAME.html beside NAME.cager)");
  cmd->add_option("--mesh", o->mesh, "Reference mesh, instead of the one report.json names (`inputs.mesh`)");
  cmd->add_option("--frames", o->frames, "Input frames, instead of those report.json names; for a .cager file, the "
                  "frames to measure the error against");
  cmd->add_option("--max-mb", o->max_mb, "Size limit of the page (MB): positions are quantised, then frames "
                  "subsampled, to stay under it")
      ->capture_default_str()->check(CLI::PositiveNumber);
  add_global_flags(*cmd, global);
  cmd->callback([o, &global] { run_report(*o, global); });
}

}  // namespace cager::cli
