// `cager bench`: the end-to-end benchmark over a data folder (each dataset a
// reference.obj, animation.pc2 and cage.obj). Every run is a real
// `cager encode` in a child process, so peak memory is per run.

#include "cmd_encode.hpp"
#include "cmd_report.hpp"
#include "commands.hpp"
#include "report.hpp"
#include "study.hpp"
#include "svg_plot.hpp"

#include <cager/demo.hpp>
#include <cager/errors.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <numeric>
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
  /// Automatic cage sizes of the error-against-bytes curve (empty: none):
  /// each dataset encoded with `--cage auto --cage-vertices N` (caging by
  /// example) and packed, with the first of --configs (lsq:none by default).
  std::vector<Index> curve;
  /// With --curve: each size also encoded with `--correct-linf X` for each
  /// X here (0: without corrections), with the first run's cage (the same
  /// cage by example, built once per size).
  std::vector<double> curve_correct = {0.0};
  Index curve_correct_nonzeros = CorrectionOptions{}.max_nonzeros;  ///< their --correct-nonzeros
  /// Figures of other methods to draw beside the curve (JSON, see
  /// bench/peers/dem_bones.json), or empty.
  std::string peers;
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

/// One point of the error-against-bytes curve: an encode with an automatic
/// cage of `vertices` vertices, packed; a point marked "failed" when the run
/// failed, so that the table says so rather than leaving it out.
nlohmann::json curve_point(const BenchCommandOptions& o, const std::string& name, Index vertices,
                           const std::string& config, double correct, const std::string& cage,
                           const GlobalOptions& global) {
  const auto colon = config.find(':');
  EncodeCommandOptions e;
  e.mesh = o.data + "/" + name + "/reference.obj";
  e.frames = o.data + "/" + name + "/animation.pc2";
  e.cage = cage.empty() ? "auto" : cage;
  e.cage_vertices = vertices;
  e.correct_linf = correct;
  e.correct_nonzeros = o.curve_correct_nonzeros;
  e.solver = config.substr(0, colon);
  e.reg = colon != std::string::npos ? config.substr(colon + 1) : "none";
  e.out = correct > 0 ? fmt::format("{}/{}/curve/v{}-c{}", o.out, name, vertices, correct)
                      : fmt::format("{}/{}/curve/v{}", o.out, name, vertices);
  e.pack = e.out + "/" + name + ".cager";
  say(global, fmt::format("bench: {} curve, automatic cage of {} vertices, {}{} ...\n", name, vertices, config,
                          correct > 0 ? fmt::format(", --correct-linf {}", correct) : std::string()));
  GlobalOptions quiet = global;
  quiet.quiet = true;
  if (!in_child([&] { run_encode(e, quiet); })) {
    say(global, fmt::format("bench: {} curve {} vertices FAILED\n", name, vertices));
    return nlohmann::json{{"dataset", name}, {"config", config}, {"requested_vertices", vertices},
                          {"correct_linf", correct}, {"failed", true}};
  }
  const nlohmann::json r = read_json(e.out + "/report.json");
  const nlohmann::json& p = r["pack"];
  return nlohmann::json{{"dataset", name}, {"config", config}, {"requested_vertices", vertices},
                        {"cage_vertices", r["cage_vertices"]}, {"bytes", p["bytes"]},
                        {"l2_mean_decoded", p["l2_mean_decoded"]}, {"linf_max_decoded", p["linf_max_decoded"]},
                        {"l2_mean", r["l2_mean"]}, {"linf_max", r["linf_max"]}, {"bits", p["bits"]},
                        {"encode_ms", r["timings_ms"]["encode"]}, {"total_ms", r["timings_ms"]["total"]},
                        {"correct_linf", correct},
                        {"corrected_points", r.contains("corrections") ? r["corrections"]["points"] : nlohmann::json(0)},
                        {"cage_path", e.out + "/cage.obj"}};
}

/// The curve of one dataset: a Markdown table (cager's points, then the
/// peers' rows) and two SVG charts (mean L2 and max Linf, in % of the
/// diagonal, against KB), the peers as segments across their byte counts.
std::string curve_section(const BenchCommandOptions& o, const std::string& name, const nlohmann::json& points,
                          const nlohmann::json& peers, const GlobalOptions& global) {
  std::string md = fmt::format(
      "\n### {}\n\n| method | cage vertices | corrected points | bytes | L2 mean % (decoded) | Linf max % (decoded) "
      "| total s |\n|---|---:|---:|---:|---:|---:|---:|\n",
      name);
  // One series per --correct-linf value, in the order given.
  std::vector<svg::Series> l2_series, linf_series;
  const std::vector<std::string> own_colors = {"#1f77b4", "#17becf", "#8c564b", "#e377c2"};
  for (std::size_t c = 0; c < o.curve_correct.size(); ++c) {
    const double correct = o.curve_correct[c];
    svg::Series l2, linf;
    l2.name = linf.name = correct > 0 ? fmt::format("cager, --correct-linf {}", correct) : "cager";
    l2.color = linf.color = own_colors[c % own_colors.size()];
    for (const nlohmann::json& p : points) {
      if (p.value("correct_linf", 0.0) != correct) continue;
      const std::string method = fmt::format("cager {}{}", p["config"].get<std::string>(),
                                             correct > 0 ? fmt::format(", --correct-linf {}", correct) : "");
      if (p.value("failed", false)) {
        md += fmt::format("| {} | {} (requested) | | failed | | | |\n", method, p["requested_vertices"].get<long>());
        continue;
      }
      md += fmt::format("| {} | {} | {} | {} | {:.3f} | {:.2f} | {:.1f} |\n", method, p["cage_vertices"].get<long>(),
                        p["corrected_points"].get<long>(), p["bytes"].get<long>(),
                        100.0 * p["l2_mean_decoded"].get<double>(), 100.0 * p["linf_max_decoded"].get<double>(),
                        p["total_ms"].get<double>() / 1000.0);
      l2.x.push_back(p["bytes"].get<double>() / 1000.0);
      l2.y.push_back(100.0 * p["l2_mean_decoded"].get<double>());
      linf.x.push_back(l2.x.back());
      linf.y.push_back(100.0 * p["linf_max_decoded"].get<double>());
    }
    // Each line from the fewest bytes to the most (a larger cage can pack smaller).
    std::vector<std::size_t> order(l2.x.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return l2.x[a] < l2.x[b]; });
    for (svg::Series* series : {&l2, &linf}) {
      svg::Series sorted = *series;
      for (std::size_t i = 0; i < order.size(); ++i) sorted.x[i] = series->x[order[i]], sorted.y[i] = series->y[order[i]];
      *series = std::move(sorted);
    }
    l2_series.push_back(l2);
    linf_series.push_back(linf);
  }
  const std::vector<std::string> colors = {"#d62728", "#ff7f0e", "#2ca02c", "#9467bd"};
  std::size_t k = 0;
  if (peers.contains(name))
    for (const nlohmann::json& peer : peers[name]) {
      std::vector<double> kb;
      for (const nlohmann::json& b : peer["bytes"]) kb.push_back(b.get<double>() / 1000.0);
      std::sort(kb.begin(), kb.end());
      std::string bytes;
      for (const nlohmann::json& b : peer["bytes"]) bytes += (bytes.empty() ? "" : ", ") + fmt::format("{}", b.get<long>());
      md += fmt::format("| {} | | {} | {:.3f} | {:.2f} | |\n", peer["name"].get<std::string>(), bytes,
                        100.0 * peer["l2_mean"].get<double>(), 100.0 * peer["linf_max"].get<double>());
      const std::string color = colors[k++ % colors.size()];
      for (auto [series, key] : {std::pair{&l2_series, "l2_mean"}, std::pair{&linf_series, "linf_max"}}) {
        svg::Series s;
        s.name = peer["name"].get<std::string>();
        s.x = kb;
        s.y.assign(kb.size(), 100.0 * peer[key].get<double>());
        s.color = color;
        s.dash = "6 3";
        series->push_back(s);
      }
    }
  for (const auto& [what, series] : {std::pair{"l2", l2_series}, std::pair{"linf", linf_series}}) {
    const std::string path = fmt::format("{}/curve-{}-{}.svg", o.out, name, what);
    const bool is_l2 = std::string(what) == "l2";
    svg::ChartOptions chart;
    chart.title = fmt::format("{}: {} against bytes", name, is_l2 ? "mean L2" : "max Linf");
    chart.x_label = "KB";
    chart.y_label = is_l2 ? "L2 mean, % of diagonal" : "Linf max, % of diagonal";
    write_text(path, svg::line_chart(series, chart));
    say(global, fmt::format("bench: wrote {}\n", path));
  }
  return md;
}

/// The runs that failed among `runs` (each a JSON object, "failed" when so).
std::size_t failed_runs(const nlohmann::json& runs) {
  return static_cast<std::size_t>(
      std::count_if(runs.begin(), runs.end(), [](const nlohmann::json& r) { return r.value("failed", false); }));
}

/// After every table is written: a failed run makes the command fail too,
/// so that a script does not take a table with holes for a complete one.
void throw_if_failed(const nlohmann::json& runs, const std::string& table) {
  if (const std::size_t failed = failed_runs(runs); failed > 0)
    throw Error(fmt::format("bench: {} of {} runs failed (their rows in {} say \"failed\"; the errors are above)",
                            failed, runs.size(), table));
}

/// Every dataset's error-against-bytes curve: curve.md, curve.json and the charts.
nlohmann::json run_curve(const BenchCommandOptions& o, const std::vector<std::string>& names, const GlobalOptions& global) {
  const std::string config = o.configs == BenchCommandOptions{}.configs ? "lsq:none" : o.configs.front();
  const nlohmann::json peers = o.peers.empty() ? nlohmann::json::object() : read_json(o.peers);
  nlohmann::json all = nlohmann::json::array();
  std::string md = "Error against bytes: each automatic cage size encoded (caging by example), packed, decoded";
  if (peers.contains("source")) md += "; beside it " + peers["source"].get<std::string>();
  md += ".\n";
  for (const std::string& name : names) {
    nlohmann::json points = nlohmann::json::array();
    for (const Index vertices : o.curve) {
      std::string cage;  // the first run builds it; the others reuse it
      for (const double correct : o.curve_correct) {
        const nlohmann::json p = curve_point(o, name, vertices, config, correct, cage, global);
        if (cage.empty() && !p.value("failed", false)) cage = p["cage_path"].get<std::string>();
        points.push_back(p);
      }
    }
    all.insert(all.end(), points.begin(), points.end());
    md += curve_section(o, name, points, peers.value("datasets", nlohmann::json::object()), global);
  }
  write_study(o.out, "curve", all, md, global);
  return all;
}

}  // namespace

void run_bench(const BenchCommandOptions& o, const GlobalOptions& global) {
  make_directory(o.out);
  const std::vector<std::string> configs =
      o.compression && o.configs == BenchCommandOptions{}.configs ? std::vector<std::string>{"maxvol:spectral"} : o.configs;
  const std::vector<std::string> names = dataset_names(o);
  if (o.coords.empty()) throw InvalidInputError("bench: --coords needs at least one coordinate system");
  if (!o.curve.empty()) {
    if (o.compression || o.scaling) throw InvalidInputError("bench: --curve runs alone (not with --compression or --scaling)");
    const nlohmann::json points = run_curve(o, names, global);
    write_runs_index(o.out, "cager bench", global);
    throw_if_failed(points, o.out + "/curve.md");
    return;
  }
  BenchTables tables;
  for (const std::string& name : names)
    for (const std::string& coords : o.coords)
      for (const std::string& config : configs) run_one(o, name, coords, config, global, tables);
  if (o.scaling) tables.md += scaling_table(o, global);
  write_study(o.out, "bench", tables.all, tables.md, global);
  if (o.compression) write_study(o.out, "compression", tables.compression, tables.compression_md, global, "\n");
  write_runs_index(o.out, "cager bench", global);
  throw_if_failed(tables.all, o.out + "/bench.md");
}

void add_bench_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<BenchCommandOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "End-to-end benchmark: encode every dataset of a data folder, tabulate every measure");
  cmd->add_option("--data", o->data, "Folder of datasets (each with reference.obj, animation.pc2, cage.obj)")
      ->capture_default_str();
  cmd->add_option("--datasets", o->datasets, "Only these datasets (space or comma separated)")->delimiter(',');
  cmd->add_option("--configs", o->configs, "solver:regularization pairs to run")->capture_default_str();
  add_coords_options(*cmd, o->coords, o->hc_resolution,
                     "Coordinate systems (mvc, green, harmonic, W.npy), comma separated: every config runs with each");
  cmd->add_option("-o,--out", o->out, "Output directory (bench.json, bench.md, one encode per run)")
      ->capture_default_str();
  cmd->add_flag("--scaling", o->scaling, "Also time each stage as points, cage size and frames double");
  cmd->add_flag("--compression", o->compression,
                "Pack every encode (default setting only, unless --configs) into a .cager file; tabulate sizes, ratios, "
                "errors before and after quantisation and decode times (compression.md, compression.json)");
  cmd->add_option("--curve", o->curve,
                  "Error against bytes: encode each dataset with an automatic cage of each of these vertex counts "
                  "(caging by example) and pack it, with the first of --configs (default lsq:none); "
                  "curve.md, curve.json, curve-DATASET-{l2,linf}.svg. Runs alone: no other table")
      ->delimiter(',');
  cmd->add_option("--curve-correct", o->curve_correct,
                  "With --curve: also encode each size with --correct-linf X for each X (0: without), with the cage "
                  "of its first run")
      ->delimiter(',')->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--curve-correct-nonzeros", o->curve_correct_nonzeros, "With --curve-correct: --correct-nonzeros")
      ->capture_default_str()->check(CLI::Range(Index{5}, Index{1} << 20));
  cmd->add_option("--peers", o->peers, "With --curve: other methods' figures to draw beside it "
                  "(JSON: {\"source\": TEXT, \"datasets\": {NAME: [{\"name\", \"l2_mean\", \"linf_max\", \"bytes\": [...]}]}})")
      ->check(CLI::ExistingFile);
  add_study_callback(*cmd, global, o, run_bench);
}

}  // namespace cager::cli
