// `cager bench`: the end-to-end benchmark over a data folder (each dataset a
// reference.obj, animation.pc2 and cage.obj). Every run is a real
// `cager encode` in a child process, so peak memory is per run.

#include "cmd_encode.hpp"
#include "cmd_report.hpp"
#include "commands.hpp"
#include "report.hpp"
#include "study.hpp"

#include <cager/demo.hpp>
#include <cager/errors.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

namespace cager::cli {

namespace fs = std::filesystem;

struct BenchCommandOptions {
  std::string data = "../shared/data";
  std::vector<std::string> datasets;  ///< empty: every folder with the three files
  /// solver:regularization pairs
  std::vector<std::string> configs = {"maxvol:spectral", "maxvol:none", "lsq:none"};
  /// Coordinate systems (or W.npy files): every config runs with each.
  std::vector<std::string> coords = {"mvc"};
  int hc_resolution = CoordinatesOptions{}.harmonic.resolution;
  std::string out = "bench-results";
  bool scaling = false;
  /// Also pack every default-setting encode into a .cager file and tabulate
  /// the compression (compression.md, compression.json).
  bool compression = false;
};

namespace {

/// Runs `work` in a child process; returns false if it failed.
template <typename Work>
bool in_child(Work&& work) {
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid < 0) throw IoError("bench: fork failed");
  if (pid == 0) {
    int code = 0;
    try {
      work();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cager bench: %s\n", e.what());
      code = 1;
    }
    std::fflush(stdout);
    std::_Exit(code);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

/// One row of the compression table from an encode report with a "pack" object.
std::string compression_row(const std::string& name, const nlohmann::json& r) {
  const nlohmann::json& p = r["pack"];
  return fmt::format("| {} | {} | {} | {} | {} | {:.1f}:1 | {} / {} | {:.3e} | {:.3e} | {:+.2f}% | {:.3e} | {:.3e} | {:.0f} | {:.0f} | {:.0f} | {:.3f} |\n",
                     name, r["points"].get<long>(), r["frames"].get<long>(),
                     static_cast<long>(p["raw_float32_bytes"].get<double>()), p["bytes"].get<long>(),
                     p["ratio"].get<double>(), p["bits"].get<int>(), p["levels"].get<long>(),
                     r["l2_mean"].get<double>(), p["l2_mean_decoded"].get<double>(),
                     100.0 * (p["l2_mean_decoded"].get<double>() / r["l2_mean"].get<double>() - 1.0),
                     r["linf_max"].get<double>(), p["linf_max_decoded"].get<double>(),
                     r["timings_ms"]["encode"].get<double>(), p["pack_ms"].get<double>(),
                     p["decode_coordinates_ms"].get<double>(), p["decode_ms_per_frame"].get<double>());
}

/// The datasets to run: those named, or every folder of the data folder
/// with the three files, sorted.
std::vector<std::string> dataset_names(const BenchCommandOptions& o) {
  std::vector<std::string> names = o.datasets;
  if (!names.empty()) return names;
  if (!fs::is_directory(o.data)) throw IoError(o.data + ": not a directory");
  for (const auto& e : fs::directory_iterator(o.data))
    if (fs::exists(e.path() / "reference.obj") && fs::exists(e.path() / "animation.pc2") &&
        fs::exists(e.path() / "cage.obj"))
      names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// The tables and reports of the runs.
struct BenchTables {
  nlohmann::json all = nlohmann::json::array();
  std::string md = encode_table_header();
  std::string compression_md =
      "| dataset | points | frames | raw float32 bytes | .cager bytes | ratio | bits / levels | L2 mean | L2 mean decoded | "
      "quantisation adds | Linf max | Linf max decoded | encode ms | pack ms | decode: coordinates ms | decode ms a frame |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  nlohmann::json compression = nlohmann::json::array();
};

/// One encode of dataset `name` with `coords` and `config` (solver:reg) in a
/// child process, its rows added to the tables.
void run_one(const BenchCommandOptions& o, const std::string& name, const std::string& coords,
             const std::string& config, const GlobalOptions& global, BenchTables& tables) {
  // One folder per system beside the others: OUT/dataset/coords/solver-reg.
  const std::string coords_dir = fs::path(coords).extension() == ".npy" ? fs::path(coords).stem().string() : coords;
  const auto colon = config.find(':');
  EncodeCommandOptions e;
  e.mesh = o.data + "/" + name + "/reference.obj";
  e.frames = o.data + "/" + name + "/animation.pc2";
  e.cage = o.data + "/" + name + "/cage.obj";
  e.coords = coords;
  e.hc_resolution = o.hc_resolution;
  e.solver = config.substr(0, colon);
  if (colon != std::string::npos) e.reg = config.substr(colon + 1);
  e.out = o.out + "/" + name + "/" + coords_dir + "/" + e.solver + "-" + e.reg;
  if (o.compression) e.pack = e.out + "/" + name + ".cager";
  say(global, fmt::format("bench: {} {} {} ...\n", name, coords, config));
  GlobalOptions quiet = global;
  quiet.quiet = true;
  if (!in_child([&] { run_encode(e, quiet); })) {
    say(global, fmt::format("bench: {} {} {} FAILED\n", name, coords, config));
    tables.md += fmt::format("| {} | {} | {} | failed |\n", name, coords, config);
    tables.all.push_back({{"dataset", name}, {"coords", coords}, {"config", config}, {"failed", true}});
    return;
  }
  nlohmann::json r = read_json(e.out + "/report.json");
  r["dataset"] = name;
  r["config"] = config;
  tables.md += encode_table_row(name, config, r);
  if (o.compression && r.contains("pack")) {
    const std::string label = o.coords.size() > 1 ? name + " (" + coords + ")" : name;
    tables.compression_md += compression_row(label, r);
    tables.compression.push_back({{"dataset", name}, {"coords", coords}, {"config", config}, {"points", r["points"]},
                                  {"frames", r["frames"]}, {"l2_mean", r["l2_mean"]}, {"linf_max", r["linf_max"]},
                                  {"encode_ms", r["timings_ms"]["encode"]}, {"pack", r["pack"]}});
  }
  r.erase("per_frame");
  r.erase("singular_values");
  tables.all.push_back(r);
}

/// How each stage scales when points, cage size and frames double, on the
/// built-in scene (so every size exists): a Markdown table.
std::string scaling_table(const BenchCommandOptions& o, const GlobalOptions& global) {
  std::string md =
      "\n| case | points | cage V | frames | coordinates ms | selection ms | factorisation ms | inversion ms | measures ms | encode ms |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  struct Case { const char* name; const char* slug; Index resolution, segments, frames; };
  // Points grow as resolution^2 / 8 (x1.41 resolution doubles them); the
  // cage has 8 (segments + 1) + 2 vertices.
  for (const Case c : {Case{"base", "base", 96, 16, 48}, Case{"2x points", "points", 136, 16, 48},
                       Case{"2x cage", "cage", 96, 33, 48}, Case{"2x frames", "frames", 96, 16, 96}}) {
    const std::string dir = o.out + "/scaling/" + c.slug;
    const bool ok = in_child([&] {
      const DemoScene s = make_demo_scene({.frames = c.frames, .resolution = c.resolution, .cage_segments = c.segments});
      make_directory(dir);
      write_obj(dir + "/shape.obj", s.shape.V, s.shape.F);
      write_obj(dir + "/cage.obj", s.cage.V, s.cage.F);
      write_pc2(dir + "/anim.pc2", s.sequence.X);
      EncodeCommandOptions e;
      e.mesh = dir + "/shape.obj";
      e.frames = dir + "/anim.pc2";
      e.cage = dir + "/cage.obj";
      e.out = dir;
      GlobalOptions quiet = global;
      quiet.quiet = true;
      run_encode(e, quiet);
    });
    if (!ok) continue;
    const nlohmann::json r = read_json(dir + "/report.json");
    const auto& t = r["timings_ms"];
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", c.name,
                      r["points"].get<long>(), r["cage_vertices"].get<long>(), r["frames"].get<long>(),
                      format_cell(t["coordinates"], "{:.1f}"), format_cell(t["selection"], "{:.1f}"),
                      format_cell(t["factorisation"], "{:.1f}"), format_cell(t["inversion"], "{:.2f}"),
                      format_cell(t["measures"], "{:.1f}"), format_cell(t["encode"], "{:.1f}"));
  }
  return md;
}

}  // namespace

void run_bench(const BenchCommandOptions& o, const GlobalOptions& global) {
  make_directory(o.out);
  const std::vector<std::string> configs =
      o.compression && o.configs == BenchCommandOptions{}.configs ? std::vector<std::string>{"maxvol:spectral"} : o.configs;
  const std::vector<std::string> names = dataset_names(o);
  if (o.coords.empty()) throw InvalidInputError("bench: --coords needs at least one coordinate system");
  BenchTables tables;
  for (const std::string& name : names)
    for (const std::string& coords : o.coords)
      for (const std::string& config : configs) run_one(o, name, coords, config, global, tables);
  if (o.scaling) tables.md += scaling_table(o, global);
  write_study(o.out, "bench", tables.all, tables.md, global);
  if (o.compression) write_study(o.out, "compression", tables.compression, tables.compression_md, global, "\n");
  write_runs_index(o.out, "cager bench", global);
}

void add_bench_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<BenchCommandOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "End-to-end benchmark: encode every dataset of a data folder, tabulate every measure");
  cmd->add_option("--data", o->data, "Folder of datasets (each with reference.obj, animation.pc2, cage.obj)")
      ->capture_default_str();
  cmd->add_option("--datasets", o->datasets, "Only these datasets");
  cmd->add_option("--configs", o->configs, "solver:regularization pairs to run")->capture_default_str();
  add_coords_options(*cmd, o->coords, o->hc_resolution,
                     "Coordinate systems (mvc, green, harmonic, W.npy), comma separated: every config runs with each");
  cmd->add_option("-o,--out", o->out, "Output directory (bench.json, bench.md, one encode per run)")
      ->capture_default_str();
  cmd->add_flag("--scaling", o->scaling, "Also time each stage as points, cage size and frames double");
  cmd->add_flag("--compression", o->compression,
                "Pack every encode (default setting only, unless --configs) into a .cager file; tabulate sizes, ratios, "
                "errors before and after quantisation and decode times (compression.md, compression.json)");
  add_study_callback(*cmd, global, o, run_bench);
}

}  // namespace cager::cli
