// `cager compare`: the grid {lsq, maxvol, rectmaxvol} x {none, global,
// spectral} on one sequence. The coordinates are computed once and passed to
// the later runs as user weights (the same F), so the grid costs one
// coordinate computation.

#include "cmd_compare.hpp"

#include "cmd_report.hpp"
#include "commands.hpp"
#include "inputs.hpp"
#include "report.hpp"
#include "svg_plot.hpp"

#include <cager/errors.hpp>
#include <cager/noise.hpp>
#include <cager/io/obj.hpp>

#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>

namespace cager::cli {

namespace fs = std::filesystem;

namespace {

double num(const nlohmann::json& v) { return v.is_number() ? v.get<double>() : NAN; }

std::string solver_color(const std::string& solver) {
  if (solver == "lsq") return "#d62728";
  if (solver == "maxvol") return "#1f77b4";
  if (solver == "rectmaxvol") return "#2ca02c";
  return "#7f7f7f";
}

std::string reg_dash(const std::string& reg) {
  if (reg == "global") return "8,4";
  if (reg == "spectral") return "2,3";
  return "";
}

std::vector<double> values(const nlohmann::json& a) {
  std::vector<double> v;
  for (const auto& x : a) v.push_back(num(x));
  return v;
}

std::vector<double> values(const Eigen::VectorXd& a) { return {a.data(), a.data() + a.size()}; }

std::vector<double> iota_from(std::size_t n, double first) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = first + static_cast<double>(i);
  return v;
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::string p = path;
  for (std::size_t start = 0; start <= p.size();) {
    const std::size_t end = std::min(p.find(':', start), p.size());
    const fs::path candidate = fs::path(p.substr(start, end - start)) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return true;
    start = end + 1;
  }
  return false;
}

/// rsvg-convert SVG -> PNG in a child process (no shell); false on failure.
bool svg_to_png(const std::string& svg, const std::string& png) {
  const pid_t pid = ::fork();
  if (pid < 0) return false;
  if (pid == 0) {
    const std::string out = png + ".tmp";
    ::execlp("rsvg-convert", "rsvg-convert", "-o", out.c_str(), svg.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) return false;
  std::error_code ec;
  fs::rename(png + ".tmp", png, ec);  // atomic: a reader never sees half a PNG
  return !ec;
}

}  // namespace

nlohmann::json run_compare(const CompareCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const EncodeCommandOptions& base = o.encode;
  const auto t_read = std::chrono::steady_clock::now();
  const Mesh mesh = read_obj(base.mesh);
  const Mesh cage = read_cage(base.cage);
  const Sequence clean = read_frames_for(base.frames, mesh, base.mesh);
  check_reference(base.reference, clean);
  const double read_ms = ms_since(t_read);
  const bool noisy = base.noise > 0.0;
  const Sequence input = noisy ? add_noise(clean, base.noise, base.seed, base.reference) : Sequence{};
  const Sequence& seq = noisy ? input : clean;
  std::string dataset = fs::path(base.mesh).parent_path().filename().string();
  if (dataset.empty()) dataset = fs::path(base.mesh).stem().string();
  make_directory(o.out);

  nlohmann::json settings = nlohmann::json::array();
  std::string md = fmt::format("# cager compare: {}\n\n", dataset);
  md += fmt::format("Inputs: `{}`, `{}`, `{}`; coordinates {}; term {}; spectral s = {}{}, lambda = {}; "
                    "global mu = {}; rectmaxvol rows = {}.\n",
                    base.mesh, base.frames, base.cage, base.coords, base.term, base.spectrum,
                    base.spectrum_tau > 0 ? fmt::format(" (adaptive tau = {})", base.spectrum_tau) : "",
                    base.lambda, base.mu, base.rows > 0 ? std::to_string(base.rows) : "2m");
  if (noisy)
    md += fmt::format("Noise: every point of every frame displaced by up to {} x diagonal (seed {}); "
                      "the main table measures against the noisy input.\n",
                      base.noise, base.seed);
  md += "\n" + encode_table_header();
  std::string timing_md =
      "| solver:reg | regularized dirs | ridge | cond F^T F | selection ms | factorisation ms | "
      "inversion ms (all frames) | inversion us/frame | measures ms |\n"
      "|---|---:|---|---:|---:|---:|---:|---:|---:|\n";
  std::string noise_md =
      "| solver:reg | Linf max (noisy input) | Linf max (clean input) | Linf mean (clean) | "
      "L2 mean (noisy input) | L2 mean (clean input) |\n|---|---:|---:|---:|---:|---:|\n";

  std::optional<Eigen::MatrixXd> F;  // computed by the first run, reused by the rest
  double coordinates_ms = 0;
  Eigen::VectorXd sv_F, sv_FH, sv_FS;
  std::map<std::string, Eigen::MatrixXd> displacement_cages;  // reg -> cages of displacement_solver
  std::vector<svg::Series> l2_series, linf_series;
  double best_l2 = INFINITY;

  for (const std::string& solver : o.solvers)
    for (const std::string& reg : o.regs) {
      const std::string config = solver + ":" + reg;
      say(global, fmt::format("compare: {} {} ...\n", dataset, config));
      EncodeCommandOptions e = base;
      e.solver = solver;
      e.reg = reg;
      try {
        EncodeOptions options = make_encode_options(e, cage.V.rows(), cage.F.rows(), make_progress(global));
        if (F) options.weights = *F;
        const EncodeResult result = encode(seq, cage.V, cage.F, options);
        if (!F) {
          F = result.F;
          coordinates_ms = result.timings.coordinates;
        }
        EncodeSettings s{.mesh = base.mesh, .frames = base.frames, .cage = base.cage, .coords = base.coords,
                         .term = base.term, .cage_vertices = cage.V.rows(), .cage_faces = cage.F.rows()};
        s.read_ms = read_ms;
        nlohmann::json r = encode_report(result, options, s);
        r["config"] = config;
        r["dataset"] = dataset;
        if (noisy) r["noise"] = noise_report(result, clean, cage, base.noise, base.seed, base.reference);
        md += encode_table_row(dataset, config, r);
        const auto& t = r["timings_ms"];
        timing_md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", config,
                                 result.inverse.regularized_directions,
                                 result.inverse.ridge_added ? "yes" : "no", format_cell(r["cond_FtF"]),
                                 format_cell(t["selection"], "{:.0f}"), format_cell(t["factorisation"], "{:.0f}"),
                                 format_cell(t["inversion"], "{:.2f}"),
                                 fmt::format("{:.1f}", 1e3 * num(t["inversion"]) / static_cast<double>(seq.frames())),
                                 format_cell(t["measures"], "{:.0f}"));
        if (noisy) {
          const auto& n = r["noise"];
          noise_md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", config, format_cell(n["linf_max_noisy_input"]),
                                  format_cell(n["linf_max_clean_input"]), format_cell(n["linf_mean_clean_input"]),
                                  format_cell(n["l2_mean_noisy_input"]), format_cell(n["l2_mean_clean_input"]));
        }
        best_l2 = std::min(best_l2, result.measures.l2_mean);
        if (sv_F.size() == 0) sv_F = result.conditioning.sv_F;
        if (solver == "maxvol" && sv_FH.size() == 0) sv_FH = result.conditioning.sv_FH;
        if (solver == "rectmaxvol" && sv_FS.size() == 0) sv_FS = result.conditioning.sv_FH;
        if (solver == o.displacement_solver) displacement_cages[reg] = result.cages;
        const std::vector<double> frames_x = iota_from(static_cast<std::size_t>(seq.frames()), 0.0);
        l2_series.push_back({config, frames_x, values(r["per_frame"]["l2"]), solver_color(solver), reg_dash(reg)});
        linf_series.push_back({config, frames_x, values(r["per_frame"]["linf"]), solver_color(solver), reg_dash(reg)});
        r["report_html"] = write_run_report(o.out, solver + "-" + reg, seq, mesh, cage, result, r);
        settings.push_back(std::move(r));
      } catch (const Error& err) {
        say(global, fmt::format("compare: {} {} FAILED: {}\n", dataset, config, err.what()));
        md += fmt::format("| {} | {} | failed: {} |\n", dataset, config, err.what());
        settings.push_back({{"dataset", dataset}, {"config", config}, {"failed", true}, {"error", err.what()}});
      }
    }

  // L2 mean against the best of the grid: the "within a small factor" of the claim.
  std::string ratio_md = "| solver:reg | L2 mean / best L2 mean of the grid |\n|---|---:|\n";
  for (auto& r : settings)
    if (!r.contains("failed")) {
      r["l2_mean_over_best"] = num(r["l2_mean"]) / best_l2;
      ratio_md += fmt::format("| {} | {:.2f} |\n", r["config"].get<std::string>(), num(r["l2_mean_over_best"]));
    }

  // Plots.
  std::vector<std::string> plots;
  const std::string frame_axis = fmt::format("frame ({} frames)", seq.frames());
  write_text(o.out + "/l2.svg",
             svg::line_chart(l2_series, {.title = dataset + ": per-frame L2 error",
                                         .x_label = frame_axis, .y_label = "L2 / diagonal", .log_y = true}));
  write_text(o.out + "/linf.svg",
             svg::line_chart(linf_series, {.title = dataset + ": per-frame Linf error",
                                           .x_label = frame_axis, .y_label = "Linf / diagonal", .log_y = true}));
  plots.insert(plots.end(), {"l2", "linf"});
  std::vector<svg::Series> spectra;
  if (sv_F.size()) spectra.push_back({"F (all points)", iota_from(sv_F.size(), 1), values(sv_F), "#d62728", ""});
  if (sv_FH.size()) spectra.push_back({"F_H (MaxVol rows)", iota_from(sv_FH.size(), 1), values(sv_FH), "#1f77b4", ""});
  if (sv_FS.size()) spectra.push_back({"F_S (rect. MaxVol rows)", iota_from(sv_FS.size(), 1), values(sv_FS), "#2ca02c", "6,3"});
  if (!spectra.empty()) {
    write_text(o.out + "/spectra.svg",
               svg::line_chart(spectra, {.title = dataset + ": singular values of the fitting matrices",
                                         .x_label = "index k", .y_label = "s_k", .log_y = true}));
    plots.push_back("spectra");
  }
  nlohmann::json displacement;
  if (displacement_cages.count("none") && displacement_cages.count("spectral")) {
    const Eigen::MatrixXd& a = displacement_cages["none"];
    const Eigen::MatrixXd& b = displacement_cages["spectral"];
    const Index nv = cage.V.rows(), T = a.cols() / 3;
    const double diag = bounding_box_diagonal(seq.frame(base.reference));
    Eigen::VectorXd moved = Eigen::VectorXd::Zero(nv);
    for (Index t = 0; t < T; ++t)
      moved += (b.block(0, 3 * t, nv, 3) - a.block(0, 3 * t, nv, 3)).rowwise().norm();
    moved /= static_cast<double>(T) * diag;
    displacement = {{"solver", o.displacement_solver},
                    {"what", "mean over frames of ||C_spectral - C_none|| / diagonal, per cage vertex"},
                    {"mean", moved.mean()}, {"max", moved.maxCoeff()}, {"per_vertex", to_json(moved)}};
    write_text(o.out + "/displacement.svg",
               svg::mesh_views(cage.V, cage.F, moved,
                               {.title = dataset + ": reference cage, how far spectral regularization moves each vertex (" +
                                             o.displacement_solver + ")",
                                .value_label = "mean over frames of ||C_spectral - C_none|| / diagonal"}));
    plots.push_back("displacement");
  }
  const bool png = o.png && on_path("rsvg-convert");
  std::vector<std::string> pngs;
  if (png)
    for (const std::string& p : plots)
      if (svg_to_png(o.out + "/" + p + ".svg", o.out + "/" + p + ".png")) pngs.push_back(p);

  md += "\nL2 mean against the best of the grid:\n\n" + ratio_md;
  md += fmt::format("\nCost per stage (coordinates: {:.0f} ms once, shared by every run; read {:.0f} ms):\n\n",
                    coordinates_ms, read_ms) + timing_md;
  if (noisy) md += "\nNoise: measured against the noisy input (what was encoded) and the clean input:\n\n" + noise_md;
  md += "\nPlots:";
  for (const std::string& p : plots) md += fmt::format(" [{0}.svg]({0}.svg)", p);
  md += "\n";
  if (!pngs.empty()) {
    md += "\n";
    for (const std::string& p : pngs) md += fmt::format("![{0}]({0}.png)\n", p);
  }
  if (displacement.is_object())
    md += fmt::format("\nSpectral regularization moves the {} cage vertices by {:.3g} of the diagonal on average "
                      "(max {:.3g}) against the unregularized {} cages.\n",
                      cage.V.rows(), num(displacement["mean"]), num(displacement["max"]), o.displacement_solver);

  nlohmann::json out = {
      {"dataset", dataset},
      {"inputs", {{"mesh", base.mesh}, {"frames", base.frames}, {"cage", base.cage}}},
      {"read_ms", read_ms},
      {"coordinates_ms", coordinates_ms},
      {"best_l2_mean", best_l2},
      {"noise", noisy ? nlohmann::json{{"sigma", base.noise}, {"seed", base.seed}} : nlohmann::json()},
      {"settings", settings},
      {"spectra", {{"F", to_json(sv_F)}, {"F_H", to_json(sv_FH)}, {"F_S", to_json(sv_FS)}}},
      {"displacement", displacement},
      {"plots", plots}};
  write_json(o.out + "/compare.json", out);
  write_text(o.out + "/compare.md", md);
  say(global, md);
  write_compare_index(o.out, out, global);
  return out;
}

void add_compare_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<CompareCommandOptions>();
  EncodeCommandOptions& e = o->encode;
  CLI::App* cmd = app.add_subcommand(
      "compare", "Run the solver x regularization grid on one sequence; tabulate and plot every measure");
  cmd->add_option("--mesh", e.mesh, "Reference mesh (OBJ); its vertices are the sequence's points")->required();
  cmd->add_option("--frames", e.frames, "Animation: a .pc2 or .mdd point cache, a directory or a glob of OBJ frames")
      ->required();
  cmd->add_option("--cage", e.cage, "Reference cage (closed, outward-oriented OBJ)")->required();
  cmd->add_option("-o,--out", o->out, "Output directory (compare.md, compare.json, plots)")->required();
  cmd->add_option("--coords", e.coords, "Coordinates: mvc, green, harmonic, or a weights file W.npy")
      ->capture_default_str();
  cmd->add_option("--hc-resolution", e.hc_resolution, "Harmonic coordinates grid resolution")->capture_default_str();
  cmd->add_option("--solvers", o->solvers, "Solvers of the grid")->capture_default_str();
  cmd->add_option("--regs", o->regs, "Regularizations of the grid")->capture_default_str();
  cmd->add_option("--rows", e.rows, "Rows selected by rectmaxvol (0: 2 x unknowns)")->capture_default_str();
  cmd->add_option("--reference", e.reference, "Reference frame")->capture_default_str();
  cmd->add_option("--delta", e.delta, "MaxVol stopping tolerance")->capture_default_str();
  cmd->add_option("--spectrum", e.spectrum, "Spectral: number of last singular directions regularized")
      ->capture_default_str();
  cmd->add_option("--spectrum-tau", e.spectrum_tau, "Spectral: adaptive threshold (overrides --spectrum when > 0)")
      ->capture_default_str();
  cmd->add_option("--lambda", e.lambda, "Spectral: weight of the term, in [0, 1]")->capture_default_str();
  cmd->add_option("--mu", e.mu, "Global: weight of the term")->capture_default_str();
  cmd->add_option("--term", e.term, "Term: laplacian, cotan, differential, reference, previous, or D.npy")
      ->capture_default_str();
  cmd->add_option("--target", e.target, "Target d.npy of a user term (default 0)");
  cmd->add_option("--noise", e.noise, "Displace every input point randomly by up to SIGMA x diagonal first")
      ->capture_default_str();
  cmd->add_option("--seed", e.seed, "Seed of --noise")->capture_default_str();
  cmd->add_option("--displacement-solver", o->displacement_solver,
                  "Solver whose cages with and without spectral regularization are compared in displacement.svg")
      ->capture_default_str();
  cmd->add_flag("!--no-png", o->png, "Do not convert the plots to PNG (done when rsvg-convert is available)");
  add_global_flags(*cmd, global);
  cmd->callback([o, &global] { run_compare(*o, global); });
}

}  // namespace cager::cli
