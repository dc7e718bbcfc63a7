// `cager compare`: the grid {lsq, maxvol, rectmaxvol} x {none, global,
// spectral} on one sequence. The coordinates are computed once and passed to
// the later runs as user weights (the same W), so the grid costs one
// coordinate computation.

#include "cmd_compare.hpp"

#include "cmd_report.hpp"
#include "commands.hpp"
#include "inputs.hpp"
#include "report.hpp"
#include "study.hpp"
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

/// The sequence the grid encodes, read once.
struct CompareInputs {
  Mesh mesh;
  Mesh cage;
  Sequence clean;
  Sequence input;  // the noisy copy, empty without --noise
  bool noisy = false;
  double read_ms = 0;
  std::string dataset;

  const Sequence& encoded() const { return noisy ? input : clean; }
};

CompareInputs read_compare_inputs(const EncodeCommandOptions& base) {
  CompareInputs in;
  const auto t_read = std::chrono::steady_clock::now();
  in.mesh = read_obj(base.mesh);
  in.cage = read_cage(base.cage);
  in.clean = read_frames_for(base.frames, in.mesh, base.mesh);
  check_reference(base.reference, in.clean);
  in.read_ms = ms_since(t_read);
  in.noisy = base.noise > 0.0;
  if (in.noisy) in.input = add_noise(in.clean, base.noise, base.seed, base.reference);
  in.dataset = dataset_name(base.mesh);
  return in;
}

/// What the grid's runs leave for the tables and the plots.
struct Grid {
  nlohmann::json settings = nlohmann::json::array();
  std::string md;  // rows of the main table
  std::string timing_md =
      "| solver:reg | regularized dirs | ridge | cond F^T F | selection ms | factorisation ms | "
      "inversion ms (all frames) | inversion us/frame | measures ms |\n"
      "|---|---:|---|---:|---:|---:|---:|---:|---:|\n";
  std::string noise_md =
      "| solver:reg | Linf max (noisy input) | Linf max (clean input) | Linf mean (clean) | "
      "L2 mean (noisy input) | L2 mean (clean input) |\n|---|---:|---:|---:|---:|---:|\n";
  std::optional<Eigen::MatrixXd> W;  // computed by the first run, reused by the rest
  double coordinates_ms = 0;
  Eigen::VectorXd sv_W, sv_WH, sv_WS;
  std::map<std::string, Eigen::MatrixXd> displacement_cages;  // reg -> cages of displacement_solver
  std::vector<svg::Series> l2_series, linf_series;
  double best_l2 = INFINITY;
};

/// One encode of the grid, its report and rows added to `grid`.
void run_setting(const CompareCommandOptions& o, const CompareInputs& in, const std::string& solver,
                 const std::string& reg, const GlobalOptions& global, Grid& grid) {
  const EncodeCommandOptions& base = o.encode;
  const Sequence& seq = in.encoded();
  const std::string config = solver + ":" + reg;
  EncodeCommandOptions e = base;
  e.solver = solver;
  e.reg = reg;
  // The grid compares the cages' own fits (the paper's figures): corrected
  // coordinates only when --correct-linf asks for them.
  e.correct_linf = base.correct_linf.value_or(0.0);
  EncodeOptions options = make_encode_options(e, in.cage.V.rows(), in.cage.F.rows(), make_progress(global));
  if (grid.W) options.weights = *grid.W;
  const EncodeResult result = encode(seq, in.cage.V, in.cage.F, options);
  if (!grid.W) {
    grid.W = result.W;
    grid.coordinates_ms = result.timings.coordinates;
  }
  EncodeSettings s{.mesh = base.mesh, .frames = base.frames, .cage = base.cage, .coords = base.coords,
                   .term = base.term, .cage_vertices = in.cage.V.rows(), .cage_faces = in.cage.F.rows()};
  s.read_ms = in.read_ms;
  nlohmann::json r = encode_report(result, options, s);
  r["config"] = config;
  r["dataset"] = in.dataset;
  if (in.noisy) r["noise"] = noise_report(result, in.clean, in.cage, base.noise, base.seed, base.reference);
  grid.md += encode_table_row(in.dataset, config, r);
  const auto& t = r["timings_ms"];
  grid.timing_md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", config,
                                result.inverse.regularized_directions, result.inverse.ridge_added ? "yes" : "no",
                                format_cell(r["cond_FtF"]), format_cell(t["selection"], "{:.0f}"),
                                format_cell(t["factorisation"], "{:.0f}"), format_cell(t["inversion"], "{:.2f}"),
                                fmt::format("{:.1f}", 1e3 * num(t["inversion"]) / static_cast<double>(seq.frames())),
                                format_cell(t["measures"], "{:.0f}"));
  if (in.noisy) {
    const auto& n = r["noise"];
    grid.noise_md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", config, format_cell(n["linf_max_noisy_input"]),
                                 format_cell(n["linf_max_clean_input"]), format_cell(n["linf_mean_clean_input"]),
                                 format_cell(n["l2_mean_noisy_input"]), format_cell(n["l2_mean_clean_input"]));
  }
  grid.best_l2 = std::min(grid.best_l2, result.measures.l2_mean);
  if (grid.sv_W.size() == 0) grid.sv_W = result.conditioning.sv_W;
  if (solver == "maxvol" && grid.sv_WH.size() == 0) grid.sv_WH = result.conditioning.sv_WH;
  if (solver == "rectmaxvol" && grid.sv_WS.size() == 0) grid.sv_WS = result.conditioning.sv_WH;
  if (solver == o.displacement_solver) grid.displacement_cages[reg] = result.cages;
  const std::vector<double> frames_x = iota_from(static_cast<std::size_t>(seq.frames()), 0.0);
  grid.l2_series.push_back({config, frames_x, values(r["per_frame"]["l2"]), solver_color(solver), reg_dash(reg)});
  grid.linf_series.push_back({config, frames_x, values(r["per_frame"]["linf"]), solver_color(solver), reg_dash(reg)});
  r["report_html"] = write_run_report(o.out, solver + "-" + reg, seq, in.mesh, in.cage, result, r);
  grid.settings.push_back(std::move(r));
}

/// Every setting of the grid; a setting that fails is a row saying so.
Grid run_grid(const CompareCommandOptions& o, const CompareInputs& in, const GlobalOptions& global) {
  Grid grid;
  for (const std::string& solver : o.solvers)
    for (const std::string& reg : o.regs) {
      const std::string config = solver + ":" + reg;
      say(global, fmt::format("compare: {} {} ...\n", in.dataset, config));
      try {
        run_setting(o, in, solver, reg, global, grid);
      } catch (const Error& err) {
        say(global, fmt::format("compare: {} {} FAILED: {}\n", in.dataset, config, err.what()));
        grid.md += fmt::format("| {} | {} | failed: {} |\n", in.dataset, config, err.what());
        grid.settings.push_back(
            {{"dataset", in.dataset}, {"config", config}, {"failed", true}, {"error", err.what()}});
      }
    }
  return grid;
}

/// The SVG plots (PNG too where rsvg-convert is at hand); returns the names
/// of the plots and of the PNGs written.
std::pair<std::vector<std::string>, std::vector<std::string>> write_plots(const CompareCommandOptions& o,
                                                                          const CompareInputs& in, const Grid& grid,
                                                                          const nlohmann::json& displacement,
                                                                          const Eigen::VectorXd& moved) {
  const std::string& dataset = in.dataset;
  std::vector<std::string> plots;
  const std::string frame_axis = fmt::format("frame ({} frames)", in.encoded().frames());
  write_text(o.out + "/l2.svg",
             svg::line_chart(grid.l2_series, {.title = dataset + ": per-frame L2 error",
                                              .x_label = frame_axis, .y_label = "L2 / diagonal", .log_y = true}));
  write_text(o.out + "/linf.svg",
             svg::line_chart(grid.linf_series, {.title = dataset + ": per-frame Linf error",
                                                .x_label = frame_axis, .y_label = "Linf / diagonal", .log_y = true}));
  plots.insert(plots.end(), {"l2", "linf"});
  std::vector<svg::Series> spectra;
  const auto add_spectrum = [&spectra](const char* label, const Eigen::VectorXd& sv, const char* color,
                                       const char* dash) {
    if (sv.size()) spectra.push_back({label, iota_from(sv.size(), 1), values(sv), color, dash});
  };
  add_spectrum("F (all points)", grid.sv_W, "#d62728", "");
  add_spectrum("F_H (MaxVol rows)", grid.sv_WH, "#1f77b4", "");
  add_spectrum("F_S (rect. MaxVol rows)", grid.sv_WS, "#2ca02c", "6,3");
  if (!spectra.empty()) {
    write_text(o.out + "/spectra.svg",
               svg::line_chart(spectra, {.title = dataset + ": singular values of the fitting matrices",
                                         .x_label = "index k", .y_label = "s_k", .log_y = true}));
    plots.push_back("spectra");
  }
  if (displacement.is_object()) {
    write_text(o.out + "/displacement.svg",
               svg::mesh_views(in.cage.V, in.cage.F, moved,
                               {.title = dataset + ": reference cage, how far spectral regularization moves each vertex (" +
                                             o.displacement_solver + ")",
                                .value_label = "mean over frames of ||C_spectral - C_none|| / diagonal"}));
    plots.push_back("displacement");
  }
  std::vector<std::string> pngs;
  if (o.png && on_path("rsvg-convert"))
    for (const std::string& p : plots)
      if (svg_to_png(o.out + "/" + p + ".svg", o.out + "/" + p + ".png")) pngs.push_back(p);
  return {plots, pngs};
}

/// compare.md's head: the inputs and the knobs every setting shares.
std::string compare_head(const EncodeCommandOptions& base, const CompareInputs& in) {
  std::string md = fmt::format("# cager compare: {}\n\n", in.dataset);
  md += fmt::format("Inputs: `{}`, `{}`, `{}`; coordinates {}; term {}; spectral s = {}{}, lambda = {}; "
                    "global mu = {}; rectmaxvol rows = {}.\n",
                    base.mesh, base.frames, base.cage, base.coords, base.term,
                    base.spectrum ? std::to_string(*base.spectrum) : std::string("20 (5% of the unknowns beyond 400)"),
                    base.spectrum_tau > 0 ? fmt::format(" (adaptive tau = {})", base.spectrum_tau) : "",
                    base.lambda, base.mu, base.rows > 0 ? std::to_string(base.rows) : "2m");
  if (in.noisy)
    md += fmt::format("Noise: every point of every frame displaced by up to {} x diagonal (seed {}); "
                      "the main table measures against the noisy input.\n",
                      base.noise, base.seed);
  return md + "\n" + encode_table_header();
}

/// compare.md after the main table: the ratios to the best, the cost per
/// stage, the noise table, the plots and the displacement.
std::string compare_tail(const CompareCommandOptions& o, const CompareInputs& in, const Grid& grid,
                         const std::string& ratio_md, const std::vector<std::string>& plots,
                         const std::vector<std::string>& pngs, const nlohmann::json& displacement) {
  std::string md = "\nL2 mean against the best of the grid:\n\n" + ratio_md;
  md += fmt::format("\nCost per stage (coordinates: {:.0f} ms once, shared by every run; read {:.0f} ms):\n\n",
                    grid.coordinates_ms, in.read_ms) + grid.timing_md;
  if (in.noisy)
    md += "\nNoise: measured against the noisy input (what was encoded) and the clean input:\n\n" + grid.noise_md;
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
                      in.cage.V.rows(), num(displacement["mean"]), num(displacement["max"]), o.displacement_solver);
  return md;
}

}  // namespace

nlohmann::json run_compare(const CompareCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const EncodeCommandOptions& base = o.encode;
  const CompareInputs in = read_compare_inputs(base);
  make_directory(o.out);
  Grid grid = run_grid(o, in, global);

  // L2 mean against the best of the grid: the "within a small factor" of the claim.
  std::string ratio_md = "| solver:reg | L2 mean / best L2 mean of the grid |\n|---|---:|\n";
  for (auto& r : grid.settings)
    if (!r.contains("failed")) {
      r["l2_mean_over_best"] = num(r["l2_mean"]) / grid.best_l2;
      ratio_md += fmt::format("| {} | {:.2f} |\n", r["config"].get<std::string>(), num(r["l2_mean_over_best"]));
    }
  // How far spectral regularization moves each cage vertex against none, for
  // the displacement solver.
  nlohmann::json displacement;
  Eigen::VectorXd moved;
  if (grid.displacement_cages.count("none") && grid.displacement_cages.count("spectral")) {
    const Eigen::MatrixXd& a = grid.displacement_cages["none"];
    const Eigen::MatrixXd& b = grid.displacement_cages["spectral"];
    const Index nv = in.cage.V.rows(), T = a.cols() / 3;
    const double diag = bounding_box_diagonal(in.encoded().frame(base.reference));
    moved = Eigen::VectorXd::Zero(nv);
    for (Index t = 0; t < T; ++t)
      moved += (b.block(0, 3 * t, nv, 3) - a.block(0, 3 * t, nv, 3)).rowwise().norm();
    moved /= static_cast<double>(T) * diag;
    displacement = {{"solver", o.displacement_solver},
                    {"what", "mean over frames of ||C_spectral - C_none|| / diagonal, per cage vertex"},
                    {"mean", moved.mean()}, {"max", moved.maxCoeff()}, {"per_vertex", to_json(moved)}};
  }
  const auto [plots, pngs] = write_plots(o, in, grid, displacement, moved);
  const std::string md =
      compare_head(base, in) + grid.md + compare_tail(o, in, grid, ratio_md, plots, pngs, displacement);

  nlohmann::json out = {
      {"dataset", in.dataset},
      {"inputs", {{"mesh", base.mesh}, {"frames", base.frames}, {"cage", base.cage}}},
      {"read_ms", in.read_ms},
      {"coordinates_ms", grid.coordinates_ms},
      {"best_l2_mean", grid.best_l2},
      {"noise", in.noisy ? nlohmann::json{{"sigma", base.noise}, {"seed", base.seed}} : nlohmann::json()},
      {"settings", grid.settings},
      {"spectra", {{"F", to_json(grid.sv_W)}, {"F_H", to_json(grid.sv_WH)}, {"F_S", to_json(grid.sv_WS)}}},
      {"displacement", displacement},
      {"plots", plots}};
  write_study(o.out, "compare", out, md, global);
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
  add_coords_options(*cmd, e.coords, e.hc_resolution, "Coordinates: mvc, green, harmonic, or a weights file W.npy");
  cmd->add_option("--solvers", o->solvers, "Solvers of the grid")->capture_default_str();
  cmd->add_option("--regs", o->regs, "Regularizations of the grid")->capture_default_str();
  add_fit_options(*cmd, e);
  cmd->add_option("--displacement-solver", o->displacement_solver,
                  "Solver whose cages with and without spectral regularization are compared in displacement.svg")
      ->capture_default_str();
  cmd->add_flag("!--no-png", o->png, "Do not convert the plots to PNG (done when rsvg-convert is available)");
  add_study_callback(*cmd, global, o, run_compare);
}

}  // namespace cager::cli
