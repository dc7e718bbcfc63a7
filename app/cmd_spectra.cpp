// `cager spectra`: the spectral study of the paper's Fig. 9. For each
// coordinate system, W of the reference points against the cage, its MaxVol
// rows W_H, both spectra and the condition number gain, as JSON, a table and
// two plots.

#include "commands.hpp"
#include "inputs.hpp"
#include "report.hpp"
#include "study.hpp"
#include "svg_plot.hpp"

#include <cager/coordinates/coordinates.hpp>
#include <cager/errors.hpp>
#include <cager/io/obj.hpp>
#include <cager/measures/measures.hpp>
#include <cager/mesh.hpp>
#include <cager/selection/maxvol.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

namespace cager::cli {

struct SpectraCommandOptions {
  std::string mesh, cage, frames, out;
  std::vector<std::string> coords = {"mvc", "green", "harmonic"};
  int hc_resolution = CoordinatesOptions{}.harmonic.resolution;
  Index reference = 0;
  double delta = MaxVolOptions{}.delta;
};

namespace {

std::string system_color(const std::string& name) {
  if (name == "mvc") return "#1f77b4";
  if (name == "green") return "#2ca02c";
  if (name == "harmonic") return "#d62728";
  return "#7f7f7f";
}

/// x = (k - 1) / (m - 1): systems with different m share one axis.
std::vector<double> normalised_index(Index m) {
  std::vector<double> x(static_cast<std::size_t>(m));
  for (Index k = 0; k < m; ++k) x[static_cast<std::size_t>(k)] = m > 1 ? static_cast<double>(k) / static_cast<double>(m - 1) : 0.0;
  return x;
}

std::vector<double> values(const Eigen::ArrayXd& a) { return {a.data(), a.data() + a.size()}; }

/// A table cell: "-" when not finite.
std::string cell(double x, const char* format = "{:.3g}") {
  return format_cell(finite(x), format);
}

/// Decades a log axis needs to show every positive finite value of the series.
double decades_spanned(const std::vector<svg::Series>& series) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& s : series)
    for (double y : s.y)
      if (std::isfinite(y) && y > 0) {
        lo = std::min(lo, std::log10(y));
        hi = std::max(hi, std::log10(y));
      }
  return std::isfinite(lo) ? std::clamp(hi - lo + 0.3, 1.0, 17.0) : 5.0;
}

/// The reference points, the cage and the coordinate systems, all read,
/// parsed and checked before any work or output.
struct SpectraInputs {
  Mesh cage;
  Eigen::MatrixXd P_R;
  std::vector<CoordsChoice> choices;
  double diag = 0;
  std::string dataset;
};

SpectraInputs read_spectra_inputs(const SpectraCommandOptions& o) {
  SpectraInputs in;
  const Mesh mesh = read_mesh(o.mesh);
  in.cage = read_cage(o.cage);
  in.P_R = mesh.V;
  if (!o.frames.empty()) {
    const Sequence seq = read_frames_for(o.frames, mesh, o.mesh);
    check_reference(o.reference, seq);
    in.P_R = seq.frame(o.reference);
  } else if (o.reference != 0) {
    throw InvalidInputError("--reference needs --frames");
  }
  if (o.coords.empty()) throw InvalidInputError("--coords: give at least one coordinate system");
  for (const std::string& spec : o.coords) {
    in.choices.push_back(parse_coords(spec, o.hc_resolution));
    const CoordsChoice& c = in.choices.back();
    const Index m = c.weights ? c.weights->cols() : unknown_count(c.options.system, in.cage.V.rows(), in.cage.F.rows());
    if (in.P_R.rows() < m)
      throw InvalidInputError(o.mesh + ": " + std::to_string(in.P_R.rows()) + " points cannot determine the " +
                              std::to_string(m) + " unknowns of " + o.cage + " with " + spec + " coordinates");
  }
  in.diag = bounding_box_diagonal(in.P_R);
  in.dataset = dataset_name(o.mesh);
  return in;
}

/// spectra.md's head: the inputs, what the gains mean and the table's header.
std::string spectra_head(const SpectraCommandOptions& o, const SpectraInputs& in) {
  return fmt::format(
      "# cager spectra: {}\n\nInputs: `{}`{}, `{}` ({} points, cage of {} vertices and {} faces); MaxVol delta {}.\n"
      "gain vs F = cond(F) / cond(F_H) (the least-squares problem solved stably); gain vs F^T F = "
      "cond(F^T F) / cond(F_H) (the normal equations, the comparison of the paper's Fig. 9).\n\n"
      "| coords | unknowns | ref. residual | cond F | cond F^T F | cond F_H | gain vs F | gain vs F^T F | "
      "s_m(F) / s_1(F) | s_m(F_H) / s_1(F_H) | swaps | coordinates ms | maxvol ms | SVD ms |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
      in.dataset, o.mesh, o.frames.empty() ? "" : fmt::format(" frame {} of `{}`", o.reference, o.frames), o.cage,
      in.P_R.rows(), in.cage.V.rows(), in.cage.F.rows(), o.delta);
}

/// The study of one coordinate system: its JSON, its table row and the
/// series of both plots.
struct SystemSpectra {
  nlohmann::json json;
  std::string row;
  std::vector<svg::Series> spectra, gains;
};

SystemSpectra study_system(CoordsChoice& c, const SpectraInputs& in, const SpectraCommandOptions& o,
                           const GlobalOptions& global) {
  const Mesh& cage = in.cage;
  const Eigen::MatrixXd& P_R = in.P_R;
  const std::string& spec = c.name;
  say(global, fmt::format("spectra: {} ...\n", spec));
  c.options.progress = make_progress(global);
  auto t0 = std::chrono::steady_clock::now();
  const Eigen::MatrixXd W = c.weights ? *c.weights : compute_coordinates(cage.V, cage.F, P_R, c.options);
  const double coordinates_ms = ms_since(t0);
  if (W.rows() != P_R.rows() || (c.weights && W.cols() != cage.V.rows()))
    throw InvalidInputError(spec + ": weights are " + std::to_string(W.rows()) + " by " + std::to_string(W.cols()) +
                            ", expected " + std::to_string(P_R.rows()) + " by " + std::to_string(cage.V.rows()));
  require_finite(W, spec);
  const Eigen::MatrixXd U = cage_unknowns(c.options.system, cage.V, cage.F);
  const double residual = (W * U - P_R).rowwise().norm().maxCoeff() / (in.diag > 0 ? in.diag : 1.0);

  t0 = std::chrono::steady_clock::now();
  MaxVolResult mv = maxvol(W, {.delta = o.delta, .keep_coefficients = true, .progress = c.options.progress});
  const double maxvol_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  const Conditioning k = conditioning(W, mv.rows, {.sv_WH = {}, .B = std::move(mv.coefficients), .sv_W_through = {}});  // reuses MaxVol's B
  const double svd_ms = ms_since(t0);

  SystemSpectra out;
  const Index m = W.cols();
  const Eigen::ArrayXd sW = k.sv_W.array() / k.sv_W(0), sH = k.sv_WH.array() / k.sv_WH(0);
  const std::string color = system_color(spec);
  out.spectra.push_back({spec + ": F", normalised_index(m), values(sW), color, ""});
  out.spectra.push_back({spec + ": F_H (MaxVol)", normalised_index(m), values(sH), color, "6,3"});
  out.gains.push_back({spec + ": vs F^T F", normalised_index(k.gain_normal.size()), values(k.gain_normal.array()), color, ""});
  out.gains.push_back({spec + ": vs F", normalised_index(k.gain.size()), values(k.gain.array()), color, "6,3"});

  out.row = fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", spec, m,
                        cell(residual), cell(k.cond_W), cell(k.cond_WtW), cell(k.cond_WH), cell(k.cond_gain),
                        cell(k.cond_gain_normal), cell(sW(m - 1)), cell(sH(sH.size() - 1)), mv.iterations,
                        cell(coordinates_ms, "{:.0f}"), cell(maxvol_ms, "{:.0f}"), cell(svd_ms, "{:.0f}"));
  out.json = {{"coords", spec},
              {"hc_resolution", c.options.harmonic.resolution},
              {"points", W.rows()},
              {"unknowns", m},
              {"reference_residual", residual},
              {"cond_F", finite(k.cond_W)},
              {"cond_FtF", finite(k.cond_WtW)},
              {"cond_FH", finite(k.cond_WH)},
              {"cond_gain", finite(k.cond_gain)},
              {"cond_gain_normal", finite(k.cond_gain_normal)},
              {"maxvol", {{"iterations", mv.iterations}, {"converged", mv.converged},
                          {"log_volume_initial", mv.log_volume_initial},
                          {"log_volume_final", mv.log_volume_final}}},
              {"timings_ms", {{"coordinates", coordinates_ms}, {"maxvol", maxvol_ms}, {"svd", svd_ms}}},
              {"singular_values", {{"F", to_json(k.sv_W)}, {"F_H", to_json(k.sv_WH)}}},
              {"gain", to_json(k.gain)},
              {"gain_normal", to_json(k.gain_normal)}};
  return out;
}

/// A plot over the normalised index, its log axis spanning every value.
std::string normalised_chart(const std::vector<svg::Series>& series, const std::string& title,
                             const std::string& y_label) {
  return svg::line_chart(series, {.title = title,
                                  .x_label = "normalised index (k - 1) / (m - 1)",
                                  .y_label = y_label,
                                  .log_y = true,
                                  .log_decades = decades_spanned(series)});
}

}  // namespace

nlohmann::json run_spectra(const SpectraCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  SpectraInputs in = read_spectra_inputs(o);
  make_directory(o.out);

  nlohmann::json systems = nlohmann::json::array();
  std::vector<svg::Series> spectra, gains;
  std::string md = spectra_head(o, in);
  for (CoordsChoice& c : in.choices) {
    SystemSpectra s = study_system(c, in, o, global);
    spectra.insert(spectra.end(), s.spectra.begin(), s.spectra.end());
    gains.insert(gains.end(), s.gains.begin(), s.gains.end());
    md += s.row;
    systems.push_back(std::move(s.json));
  }

  write_text(o.out + "/spectra.svg",
             normalised_chart(spectra, in.dataset + ": singular values of F (solid), of its MaxVol rows F_H (dashed)",
                              "s_k / s_1"));
  write_text(o.out + "/gain.svg",
             normalised_chart(gains, in.dataset + ": MaxVol gain per index, against F^T F (solid) and F (dashed)",
                              "gain"));
  md += "\nPlots: [spectra.svg](spectra.svg) (normalised singular values), [gain.svg](gain.svg) (gain per index; "
        "its last value is the condition number gain).\n";
  nlohmann::json out = {{"dataset", in.dataset},
                        {"inputs", {{"mesh", o.mesh}, {"frames", o.frames}, {"cage", o.cage}}},
                        {"reference_frame", o.reference},
                        {"points", in.P_R.rows()},
                        {"cage_vertices", in.cage.V.rows()},
                        {"cage_faces", in.cage.F.rows()},
                        {"maxvol_delta", o.delta},
                        {"systems", systems}};
  write_study(o.out, "spectra", out, md, global);
  return out;
}

void add_spectra_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<SpectraCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "spectra", "Spectra of F and of its MaxVol rows for each coordinate system, and MaxVol's condition number gain "
                 "(the paper's Fig. 9)");
  cmd->add_option("--mesh", o->mesh, "Reference mesh (OBJ); its vertices are the points")->required();
  cmd->add_option("--cage", o->cage, "Reference cage (closed, outward-oriented OBJ)")->required();
  cmd->add_option("--frames", o->frames, "Animation (.pc2, .mdd, OBJ directory or glob): take the reference points "
                                         "from frame --reference instead of the mesh");
  cmd->add_option("--reference", o->reference, "Reference frame (with --frames)")->capture_default_str();
  add_coords_options(*cmd, o->coords, o->hc_resolution,
                     "Coordinate systems (mvc, green, harmonic, or W.npy), comma separated");
  cmd->add_option("--delta", o->delta, "MaxVol stopping tolerance")->capture_default_str();
  cmd->add_option("-o,--out", o->out, "Output directory (spectra.json, spectra.md, spectra.svg, gain.svg)")->required();
  add_study_callback(*cmd, global, o, run_spectra);
}

}  // namespace cager::cli
