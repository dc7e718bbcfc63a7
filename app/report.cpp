#include "report.hpp"

#include "cli_common.hpp"

#include <fmt/core.h>

#include <cmath>

namespace cager::cli {

nlohmann::json to_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Index i = 0; i < v.size(); ++i) a.push_back(finite(v(i)));
  return a;
}

nlohmann::json finite(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

namespace {

nlohmann::json to_json_int(const Eigen::VectorXi& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

nlohmann::json enclose_json(const EncloseResult& e, const EncloseOptions& o) {
  auto frames_with = [](const Eigen::VectorXi& v) { return static_cast<long>((v.array() > 0).count()); };
  return {{"margin", o.margin},
          {"rounds", o.rounds},
          {"outside_before_max", e.outside_before.maxCoeff()},
          {"outside_after_max", e.outside_after.maxCoeff()},
          {"frames_outside_before", frames_with(e.outside_before)},
          {"frames_outside_after", frames_with(e.outside_after)},
          {"frames_reverted", frames_with(e.reverted)},
          {"per_frame",
           {{"outside_before", to_json_int(e.outside_before)},
            {"outside_after", to_json_int(e.outside_after)},
            {"rounds", to_json_int(e.rounds)}}}};
}

nlohmann::json untangle_json(const UntangleResult& u, const UntangleOptions& o) {
  auto frames_with = [](const Eigen::VectorXi& a, const Eigen::VectorXi& b) {
    return static_cast<long>((a.array() > 0 || b.array() > 0).count());
  };
  return {{"margin", o.margin},
          {"rounds", o.rounds},
          {"stiffness", o.stiffness},
          {"crossings_before_max", u.crossings_before.maxCoeff()},
          {"crossings_after_max", u.crossings_after.maxCoeff()},
          {"outside_before_max", u.outside_before.maxCoeff()},
          {"outside_after_max", u.outside_after.maxCoeff()},
          {"frames_invalid_before", frames_with(u.crossings_before, u.outside_before)},
          {"frames_invalid_after", frames_with(u.crossings_after, u.outside_after)},
          {"per_frame",
           {{"crossings_before", to_json_int(u.crossings_before)},
            {"crossings_after", to_json_int(u.crossings_after)},
            {"outside_before", to_json_int(u.outside_before)},
            {"outside_after", to_json_int(u.outside_after)},
            {"rounds", to_json_int(u.rounds)}}}};
}

nlohmann::json validity_json(const ValidityResult& v) {
  return {{"points", "input frames"},
          {"frames_invalid", v.frames_invalid},
          {"outside_max", v.outside_max},
          {"outside_mean", v.outside_mean},
          {"folded_max", v.folded_max},
          {"folded_mean", v.folded_mean},
          {"self_intersections_max", v.self_intersections_max},
          {"self_intersections_mean", v.self_intersections_mean},
          {"local_intersections_max", v.local_intersections_max},
          {"distant_intersections_max", v.distant_intersections_max},
          {"winding_min", v.winding_min_all},
          {"winding_max", v.winding_max_all},
          {"per_frame",
           {{"outside", to_json_int(v.outside)},
            {"folded", to_json_int(v.folded)},
            {"covered_twice", to_json_int(v.covered_twice)},
            {"inverted", to_json_int(v.inverted)},
            {"self_intersections", to_json_int(v.self_intersections)},
            {"local_intersections", to_json_int(v.local_intersections)},
            {"winding_min", to_json(v.winding_min)},
            {"winding_max", to_json(v.winding_max)}}}};
}
// The iterations of the Lawson solver, errors as fractions of the diagonal.
nlohmann::json lawson_json(const LawsonTrace& t, const LawsonOptions& o, double diagonal) {
  const auto scaled = [&](const std::vector<double>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (double x : v) a.push_back(finite(x / (diagonal > 0 ? diagonal : 1.0)));
    return a;
  };
  return {{"iterations", o.iterations},
          {"exponent", o.exponent},
          {"frame_norm", to_string(o.frame_norm)},
          {"tolerance", o.tolerance},
          {"patience", o.patience},
          {"weight_floor", o.weight_floor},
          {"solves", t.max_error.size()},
          {"best", t.best},
          {"rms_budget", finite(o.rms_budget)},
          {"stalled", t.stalled},
          {"over_budget", t.over_budget},
          {"max_error", scaled(t.max_error)},
          {"rms_error", scaled(t.rms_error)},
          {"lower_bound", scaled(t.lower_bound)},
          {"weight_min", t.weights.size() > 0 ? t.weights.minCoeff() : 0.0},
          {"weight_max", t.weights.size() > 0 ? t.weights.maxCoeff() : 0.0}};
}
}  // namespace

nlohmann::json encode_report(const EncodeResult& r, const EncodeOptions& o,
                             const EncodeSettings& s) {
  const SequenceMeasures& m = r.measures;
  nlohmann::json j;
  j["inputs"] = {{"mesh", s.mesh}, {"frames", s.frames}, {"cage", s.cage}};
  j["frames"] = r.cages.cols() / 3;
  j["points"] = r.W.rows();
  j["cage_vertices"] = s.cage_vertices;
  j["cage_faces"] = s.cage_faces;
  j["unknowns"] = r.W.cols();
  j["coords"] = s.coords;
  j["hc_resolution"] = o.coordinates.harmonic.resolution;
  j["solver"] = to_string(o.solver);
  j["reference_frame"] = o.reference_frame;
  j["regularization"] = {
      {"kind", to_string(o.inversion.regularization)},
      {"term", o.user_term ? o.user_term->name : s.term},
      {"spectrum", o.inversion.spectrum.value_or(default_spectrum(r.W.cols()))},
      {"spectrum_default", !o.inversion.spectrum.has_value()},
      {"spectrum_tau", o.inversion.spectrum_tau},
      {"lambda", o.inversion.lambda},
      {"mu", o.inversion.mu},
      {"regularized_directions", r.inverse.regularized_directions},
      {"ridge_added", r.inverse.ridge_added}};
  if (!o.user_term && needs_sequence(o.term))
    j["regularization"]["term_neighbours"] = o.local_rigid.neighbours;  // rotated, rigid
  if (o.solver == Solver::lawson) j["lawson"] = lawson_json(r.lawson, o.lawson, m.diagonal);
  j["diagonal"] = m.diagonal;
  j["l2_mean"] = m.l2_mean;
  j["l2_max"] = m.l2_max;
  j["linf_mean"] = m.linf_mean;
  j["linf_max"] = m.linf_max;
  j["linf_worst"] = {{"point", m.worst_point}, {"frame", m.worst_frame}};
  j["jitter"] = m.jitter;
  j["motion_jitter"] = m.motion_jitter;
  j["jitter_ratio"] = m.jitter_ratio;
  j["edge_stretch_max"] = finite(m.edge_stretch_max);
  j["edge_stretch_p95"] = finite(m.edge_stretch_p95);
  j["laplacian_ratio_max"] = m.laplacian_ratio_max;
  if (m.l2.size() == 0)  // not measured (--measures none): no number that reads as an error of 0
    for (const char* key : {"diagonal", "l2_mean", "l2_max", "linf_mean", "linf_max", "jitter", "motion_jitter",
                            "jitter_ratio", "edge_stretch_max", "edge_stretch_p95", "laplacian_ratio_max",
                            "linf_worst"})
      j[key] = nullptr;
  j["reference_residual"] = r.reference_residual;
  const bool conditioned = r.conditioning.sv_W.size() > 0;
  j["cond_F"] = conditioned ? finite(r.conditioning.cond_W) : nlohmann::json();
  j["cond_FtF"] = conditioned ? finite(r.conditioning.cond_WtW) : nlohmann::json();
  j["cond_FH"] = conditioned ? finite(r.conditioning.cond_WH) : nlohmann::json();
  j["cond_gain"] = conditioned ? finite(r.conditioning.cond_gain) : nlohmann::json();
  j["cond_gain_normal"] = conditioned ? finite(r.conditioning.cond_gain_normal) : nlohmann::json();
  j["maxvol_iterations"] = r.selection.iterations;
  j["maxvol"] = {{"iterations", r.selection.iterations},
                 {"converged", r.selection.converged},
                 {"delta", o.maxvol.delta},
                 {"max_abs_coefficient", r.selection.max_abs_coefficient},
                 {"log_volume_initial", r.selection.log_volume_initial},
                 {"log_volume_final", r.selection.log_volume_final},
                 {"rows", r.selection.rows.size()}};
  j["singular_values"] = {{"fitting_matrix", to_json(r.inverse.singular_values)},
                          {"F", to_json(r.conditioning.sv_W)},
                          {"F_H", to_json(r.conditioning.sv_WH)},
                          {"gain", to_json(r.conditioning.gain)},
                          {"gain_normal", to_json(r.conditioning.gain_normal)}};
  j["timings_ms"] = {{"read", s.read_ms},
                     {"coordinates", r.timings.coordinates},
                     {"selection", r.timings.selection},
                     {"factorisation", r.timings.factorisation},
                     {"inversion", r.timings.inversion},
                     {"measures", r.timings.measures},
                     {"validity", r.timings.validity},
                     {"conditioning", r.timings.conditioning},
                     {"enclose", r.timings.enclose},
                     {"untangle", r.timings.untangle},
                     {"corrections", r.timings.corrections},
                     {"encode", r.timings.total},
                     {"write", s.write_ms},
                     {"total", s.read_ms + r.timings.total + s.write_ms}};
  j["peak_rss_mb"] = peak_rss_mb();
  j["per_frame"] = {{"l2", to_json(m.l2)}, {"linf", to_json(m.linf)}, {"linf_point", to_json_int(m.linf_point)}};
  if (r.validity.outside.size() > 0) j["validity"] = validity_json(r.validity);
  if (r.enclose.outside_before.size() > 0) j["enclose"] = enclose_json(r.enclose, o.enclose);
  if (r.untangle.outside_before.size() > 0) j["untangle"] = untangle_json(r.untangle, o.untangle);
  if (o.corrections.enabled())
    j["corrections"] = {{"linf", o.corrections.linf},
                        {"max_nonzeros", o.corrections.max_nonzeros},
                        {"max_points", o.corrections.max_points},
                        {"rounds", o.corrections.rounds},
                        {"points", r.corrections.size()},
                        {"nonzeros", r.corrections.nonzeros()},
                        {"uncorrected_linf_max", r.uncorrected_linf_max}};
  return j;
}

std::string format_cell(const nlohmann::json& v, const char* format) {
  return v.is_number() ? fmt::format(fmt::runtime(format), v.get<double>()) : "-";
}

std::string encode_table_header() {
  return "| dataset | coords | solver:reg | points | frames | cage V | unknowns | L2 mean | L2 max | Linf mean | "
         "Linf max | Linf at (point @ frame) | jitter ratio | stretch max | stretch p95 | Lap. ratio | ref. residual | cond F | cond F_H | "
         "outside max | folds max | self-int. max | swaps | read ms | coords ms | selection ms | factor. ms | inversion ms | measures ms | cond. ms | "
         "encode ms | peak MiB |\n"
         "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
         "---:|---:|---:|---:|---:|---:|---:|\n";
}

std::string encode_table_row(const std::string& name, const std::string& config, const nlohmann::json& r) {
  const auto& t = r["timings_ms"];
  const auto& c = format_cell;
  const std::string coords = r.contains("coords") && r["coords"].is_string() ? r["coords"].get<std::string>() : "-";
  const nlohmann::json none;
  const auto& v = r.contains("validity") ? r["validity"] : none;
  auto validity = [&](const char* key) { return v.is_object() && v.contains(key) ? c(v[key], "{:.0f}") : "-"; };
  const nlohmann::json& w = r.contains("linf_worst") ? r["linf_worst"] : none;
  const std::string worst = w.is_object() && w["point"].get<long>() >= 0
                                ? fmt::format("{} @ {}", w["point"].get<long>(), w["frame"].get<long>())
                                : "-";
  return fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | "
                     "{} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                     name, coords, config, r["points"].get<long>(), r["frames"].get<long>(),
                     r["cage_vertices"].get<long>(), r["unknowns"].get<long>(), c(r["l2_mean"], "{:.3g}"),
                     c(r["l2_max"], "{:.3g}"), c(r["linf_mean"], "{:.3g}"), c(r["linf_max"], "{:.3g}"), worst,
                     c(r["jitter_ratio"], "{:.3g}"), c(r["edge_stretch_max"], "{:.3g}"),
                     c(r["edge_stretch_p95"], "{:.3g}"), c(r["laplacian_ratio_max"], "{:.3g}"),
                     c(r["reference_residual"], "{:.2g}"), c(r["cond_F"], "{:.3g}"), c(r["cond_FH"], "{:.3g}"),
                     validity("outside_max"), validity("folded_max"), validity("self_intersections_max"),
                     r["maxvol_iterations"].get<long>(), c(t["read"], "{:.0f}"), c(t["coordinates"], "{:.0f}"),
                     c(t["selection"], "{:.0f}"), c(t["factorisation"], "{:.0f}"), c(t["inversion"], "{:.1f}"),
                     c(t["measures"], "{:.0f}"), c(t["conditioning"], "{:.0f}"), c(t["encode"], "{:.0f}"),
                     c(r["peak_rss_mb"], "{:.0f}"));
}

/// The summary's lines of the per-frame moves (enclose, untangle), if any ran.
std::string moves_summary(const nlohmann::json& j) {
  auto num = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : NAN; };
  std::string s;
  if (j.contains("enclose")) {
    const auto& e = j["enclose"];
    s += fmt::format("  enclose: points outside the fitted cages max {} in {} frames -> max {} in {} frames "
                     "(margin {:.3g} of the diagonal; {} frames kept as fitted)\n",
                     e["outside_before_max"].get<long>(), e["frames_outside_before"].get<long>(),
                     e["outside_after_max"].get<long>(), e["frames_outside_after"].get<long>(), num(e["margin"]),
                     e["frames_reverted"].get<long>());
  }
  if (j.contains("untangle")) {
    const auto& u = j["untangle"];
    s += fmt::format("  untangle: frames whose cage crosses itself or leaves points outside {} -> {} (crossing "
                     "pairs max {} -> {}, points outside max {} -> {}; margin {:.3g} of the diagonal, stiffness "
                     "{:.3g}; a frame it cannot make valid keeps its fit)\n",
                     u["frames_invalid_before"].get<long>(), u["frames_invalid_after"].get<long>(),
                     u["crossings_before_max"].get<long>(), u["crossings_after_max"].get<long>(),
                     u["outside_before_max"].get<long>(), u["outside_after_max"].get<long>(), num(u["margin"]),
                     num(u["stiffness"]));
  }
  return s;
}

std::string encode_summary(const nlohmann::json& j) {
  auto num = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : NAN; };
  std::string s;
  s += fmt::format("  {} frames of {} points, cage of {} vertices ({} unknowns, {} coordinates)\n",
                   j["frames"].get<long>(), j["points"].get<long>(),
                   j["cage_vertices"].get<long>(), j["unknowns"].get<long>(),
                   j["coords"].get<std::string>());
  s += fmt::format("  solver {} + {} regularization; maxvol swaps {}\n",
                   j["solver"].get<std::string>(),
                   j["regularization"]["kind"].get<std::string>(),
                   j["maxvol_iterations"].get<long>());
  if (j.contains("lawson")) {
    const auto& l = j["lawson"];
    const auto& e = l["max_error"];
    s += fmt::format("  lawson: {} solves, best {} (Linf max {:.3e} -> {:.3e}){}\n", l["solves"].get<long>(),
                     l["best"].get<long>(), num(e.front()), num(e[l["best"].get<std::size_t>()]),
                     l["stalled"].get<bool>() ? ", stopped on stall"
                     : l["over_budget"].get<bool>() ? ", stopped at the rms budget" : "");
  }
  if (j["l2_mean"].is_null()) {
    s += "  error and cage measures: not measured (--measures none)\n";
  } else {
    s += fmt::format("  error (of the diagonal): L2 mean {:.3e} max {:.3e}, Linf mean {:.3e} max {:.3e}",
                     num(j["l2_mean"]), num(j["l2_max"]), num(j["linf_mean"]), num(j["linf_max"]));
    if (j.contains("linf_worst") && j["linf_worst"]["point"].get<long>() >= 0)
      s += fmt::format(" (point {}, frame {})", j["linf_worst"]["point"].get<long>(),
                       j["linf_worst"]["frame"].get<long>());
    s += "\n";
    if (j.contains("linf_worst") && j["linf_worst"].contains("contact") && !j["linf_worst"]["contact"].is_null()) {
      const auto& c = j["linf_worst"]["contact"];
      s += fmt::format("  worst point in a contact: {:.2f}% of the diagonal from point {} at the reference, air "
                       "between, {:.2f}% apart at frame {}: a cage that does not pass between them cannot follow\n",
                       100.0 * num(c["rest"]), c["point"].get<long>(), 100.0 * num(c["apart"]),
                       j["linf_worst"]["frame"].get<long>());
    }
    s += fmt::format("  cage: jitter ratio {:.2f}, edge stretch max {:.3f} (p95 {:.3f}), Laplacian ratio {:.2f}\n",
                     num(j["jitter_ratio"]), num(j["edge_stretch_max"]), num(j["edge_stretch_p95"]),
                     num(j["laplacian_ratio_max"]));
  }
  if (!j["l2_mean"].is_null()) {  // measured
    s += fmt::format("  cond(F) {:.3g}, cond(F_H) {:.3g}", num(j["cond_F"]), num(j["cond_FH"]));
    if (num(j["cond_gain"]) > 0)
      s += fmt::format(": selection gain {:.3g} against F, {:.3g} against F^T F", num(j["cond_gain"]),
                       num(j["cond_gain_normal"]));
    s += "\n";
  }
  s += moves_summary(j);
  if (j.contains("corrections")) {
    const auto& c = j["corrections"];
    s += fmt::format("  corrections: the coordinates of {} points corrected ({} nonzeros; points whose worst error "
                     "exceeded {:.3g} of the diagonal); the errors above are of W + S (the cages with their own "
                     "coordinates W: Linf max {:.4g}; --correct-linf 0: no corrections)\n",
                     c["points"].get<long>(), c["nonzeros"].get<long>(), num(c["linf"]),
                     c.value("uncorrected_linf_max", 0.0));
  }
  if (j.contains("validity")) {
    const auto& v = j["validity"];
    s += fmt::format("  validity (input frames): {} of {} frames invalid; points outside max {} (mean {:.1f}), "
                     "in folds max {} (mean {:.1f}); self-intersecting face pairs max {} (mean {:.1f}{}); "
                     "winding numbers in [{:.3g}, {:.3g}]\n",
                     v["frames_invalid"].get<long>(), j["frames"].get<long>(), v["outside_max"].get<long>(),
                     num(v["outside_mean"]), v["folded_max"].get<long>(), num(v["folded_mean"]),
                     v["self_intersections_max"].get<long>(), num(v["self_intersections_mean"]),
                     v.contains("local_intersections_max") && v["self_intersections_max"].get<long>() > 0
                         ? fmt::format("; in a frame at most {} local folds, {} between distant parts of the cage",
                                       v["local_intersections_max"].get<long>(),
                                       v["distant_intersections_max"].get<long>())
                         : std::string(),
                     num(v["winding_min"]), num(v["winding_max"]));
  }
  const auto& t = j["timings_ms"];
  // The run's stages add up to the wall time: read, [cage], encode (split into
  // the library's stages), write, [pack], other.
  std::string stages = fmt::format("read {:.0f} ms", num(t["read"]));
  if (t.contains("cage")) stages += fmt::format(", automatic cage {:.0f}", num(t["cage"]));
  stages += fmt::format(", encode {:.0f} (coordinates {:.0f}, selection {:.0f}, factorisation {:.0f}, "
                        "inversion {:.1f}, measures {:.0f}, validity {:.0f})",
                        num(t["encode"]), num(t["coordinates"]), num(t["selection"]),
                        num(t["factorisation"]), num(t["inversion"]),
                        num(t["measures"]) + num(t["conditioning"]), num(t["validity"]));
  if (t.contains("enclose") && num(t["enclose"]) > 0) stages += fmt::format(" + enclose {:.0f}", num(t["enclose"]));
  if (t.contains("untangle") && num(t["untangle"]) > 0)
    stages += fmt::format(" + untangle {:.0f}", num(t["untangle"]));
  if (t.contains("corrections") && num(t["corrections"]) > 0)
    stages += fmt::format(" + corrections {:.0f}", num(t["corrections"]));
  stages += fmt::format(", write {:.0f}", num(t["write"]));
  if (t.contains("pack")) stages += fmt::format(", pack {:.0f}", num(t["pack"]));
  if (t.contains("other")) stages += fmt::format(", other {:.0f}", num(t["other"]));
  s += fmt::format("  time: {}; total {:.0f} ms; peak memory {:.0f} MiB\n", stages, num(t["total"]),
                   num(j["peak_rss_mb"]));
  return s;
}

}  // namespace cager::cli
