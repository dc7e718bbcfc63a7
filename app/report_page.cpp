#include "report_page.hpp"

#include "report_assets.hpp"

#include <cager/errors.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace cager::cli {

std::string base64(const void* data, std::size_t bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out((bytes + 2) / 3 * 4, '=');
  std::size_t o = 0, i = 0;
  for (; i + 2 < bytes; i += 3) {
    const unsigned v = (p[i] << 16) | (p[i + 1] << 8) | p[i + 2];
    out[o++] = kAlphabet[(v >> 18) & 63];
    out[o++] = kAlphabet[(v >> 12) & 63];
    out[o++] = kAlphabet[(v >> 6) & 63];
    out[o++] = kAlphabet[v & 63];
  }
  if (i < bytes) {
    const unsigned v = (p[i] << 16) | (i + 1 < bytes ? p[i + 1] << 8 : 0);
    out[o++] = kAlphabet[(v >> 18) & 63];
    out[o++] = kAlphabet[(v >> 12) & 63];
    if (i + 1 < bytes) out[o++] = kAlphabet[(v >> 6) & 63];
  }
  return out;
}

bool report_viewer_available() { return !report_assets().three_module.empty(); }

void require_report_viewer() {
  if (!report_viewer_available())
    throw InvalidInputError(
        "cager report needs three.js (the npm package `three`), embedded when cager is built, and this build has "
        "none: run `npm ci --prefix web` (or scripts/install_deps.sh) in the source tree, then re-run cmake and "
        "rebuild");
}

namespace {

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

/// JSON inside a <script> element: "</" would end it, and is valid JSON as "<\/".
std::string script_json(const nlohmann::json& j) {
  std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    out += s[i];
    if (s[i] == '<' && i + 1 < s.size() && s[i + 1] == '/') out += '\\';
  }
  return out;
}

template <typename T>
std::string block(const std::string& id, const std::vector<T>& v) {
  return "<script type=\"application/octet-stream\" id=\"" + id + "\">" + base64(v.data(), v.size() * sizeof(T)) +
         "</script>\n";
}

std::vector<std::uint32_t> index_bytes(const Eigen::MatrixXi& F) {
  std::vector<std::uint32_t> out(static_cast<std::size_t>(F.size()));
  std::size_t k = 0;
  for (Index f = 0; f < F.rows(); ++f)
    for (Index c = 0; c < 3; ++c) out[k++] = static_cast<std::uint32_t>(F(f, c));
  return out;
}

/// A per-frame array of report.json (`per_frame.l2`, validity's ...) when it has one value a frame.
nlohmann::json report_array(const nlohmann::json& report, std::initializer_list<const char*> path, Index frames) {
  const nlohmann::json* j = &report;
  for (const char* key : path) {
    if (!j->is_object() || !j->contains(key)) return nullptr;
    j = &(*j)[key];
  }
  if (!j->is_array() || static_cast<Index>(j->size()) != frames) return nullptr;
  return *j;
}

/// Mean over the rows of ||X_{t+1} - 2 X_t + X_{t-1}|| / diag for each
/// interior frame (null at the ends): the report's jitter, frame by frame.
nlohmann::json jitter_curve(const Eigen::MatrixXd& X, double diag) {
  const Index T = X.cols() / 3;
  nlohmann::json a = nlohmann::json::array();
  for (Index t = 0; t < T; ++t) {
    if (t == 0 || t + 1 == T) {
      a.push_back(nullptr);
      continue;
    }
    const Eigen::MatrixXd acc = X.middleCols(3 * (t + 1), 3) - 2.0 * X.middleCols(3 * t, 3) + X.middleCols(3 * (t - 1), 3);
    a.push_back(acc.rowwise().norm().mean() / diag);
  }
  return a;
}

/// The sizes of the scene agree: frames decoded, input frames of the same
/// shape, a cage every frame, triangles indexing existing points.
void check_scene(const ReportScene& scene) {
  const Index n = scene.decoded.rows(), T = scene.decoded.cols() / 3;
  const bool with_original = scene.original.size() > 0;
  if (n == 0 || T == 0 || scene.decoded.cols() != 3 * T)
    throw InvalidInputError("report: no decoded frames to show");
  if (with_original && (scene.original.rows() != n || scene.original.cols() != 3 * T))
    throw InvalidInputError(fmt::format("report: the input frames ({} points, {} frames) do not match the decoded "
                                        "ones ({} points, {} frames)",
                                        scene.original.rows(), scene.original.cols() / 3, n, T));
  if (scene.cage_vertices.cols() != 3 * T)
    throw InvalidInputError(fmt::format("report: {} cage frames for {} frames", scene.cage_vertices.cols() / 3, T));
  if (scene.faces.size() > 0 && (scene.faces.minCoeff() < 0 || scene.faces.maxCoeff() >= n))
    throw InvalidInputError("report: a triangle indexes a point out of range");
}

/// The error of every point of every frame, in scene units, from the
/// unquantised frames (the numbers the colours and curves show), its worst
/// and its 99th percentile; all empty or zero without input frames.
struct ErrorMatrix {
  Eigen::MatrixXd E;  ///< n by T
  Index worst_t = 0, worst_i = 0;
  double p99 = 0;
};

ErrorMatrix error_matrix(const ReportScene& scene) {
  ErrorMatrix err;
  if (scene.original.size() == 0) return err;
  const Index n = scene.decoded.rows(), T = scene.decoded.cols() / 3;
  err.E.resize(n, T);
  for (Index t = 0; t < T; ++t)
    err.E.col(t) = (scene.decoded.middleCols(3 * t, 3) - scene.original.middleCols(3 * t, 3)).rowwise().norm();
  err.E.maxCoeff(&err.worst_i, &err.worst_t);
  // The default colour scale: the worst alone would leave most of the shape
  // one colour.
  std::vector<double> all(err.E.data(), err.E.data() + err.E.size());
  const auto k = static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(all.size() - 1));
  std::nth_element(all.begin(), all.begin() + k, all.end());
  err.p99 = all[static_cast<std::size_t>(k)];
  return err;
}

/// The curves over every frame: the errors (report.json's, else of the
/// frames of the page), the jitters and the cage validity counts.
nlohmann::json report_curves(const ReportScene& scene, const ErrorMatrix& err, double unit) {
  const Index n = scene.decoded.rows(), T = scene.decoded.cols() / 3;
  const bool with_original = scene.original.size() > 0;
  nlohmann::json curves = nlohmann::json::array();
  auto add_curve = [&](const std::string& name, const std::string& unit_name, nlohmann::json values,
                       const std::string& colour) {
    if (!values.is_null())
      curves.push_back({{"name", name}, {"unit", unit_name}, {"values", std::move(values)}, {"colour", colour}});
  };
  const nlohmann::json& report = scene.report;
  nlohmann::json l2 = report_array(report, {"per_frame", "l2"}, T), linf = report_array(report, {"per_frame", "linf"}, T);
  std::string from = "report.json";
  if (with_original && (l2.is_null() || linf.is_null())) {
    from = "the frames of this page";
    l2 = nlohmann::json::array();
    linf = nlohmann::json::array();
    for (Index t = 0; t < T; ++t) {
      l2.push_back(std::sqrt(err.E.col(t).squaredNorm() / static_cast<double>(n)) / unit);
      linf.push_back(err.E.col(t).maxCoeff() / unit);
    }
  }
  add_curve("L2 error (fraction of the diagonal; " + from + ")", "diagonal", l2, "#1f77b4");
  add_curve("Linf error (fraction of the diagonal; " + from + ")", "diagonal", linf, "#d62728");
  add_curve("cage jitter: mean |C(t+1) - 2C(t) + C(t-1)| / diagonal", "diagonal",
            T >= 3 ? jitter_curve(scene.cage_vertices, unit) : nlohmann::json(), "#2ca02c");
  if (with_original)
    add_curve("input motion jitter: the same of the input points", "diagonal",
              T >= 3 ? jitter_curve(scene.original, unit) : nlohmann::json(), "#7f7f7f");
  add_curve("cage validity: input points outside the cage", "points",
            report_array(report, {"validity", "per_frame", "outside"}, T), "#9467bd");
  add_curve("cage validity: points in folds (covered twice or inverted)", "points",
            report_array(report, {"validity", "per_frame", "folded"}, T), "#8c564b");
  add_curve("cage validity: self-intersecting face pairs", "pairs",
            report_array(report, {"validity", "per_frame", "self_intersections"}, T), "#e377c2");
  return curves;
}

/// The report without what the page shows otherwise or does not need.
nlohmann::json shown_report_of(const nlohmann::json& report) {
  nlohmann::json shown_report = report;
  if (shown_report.is_object()) {
    shown_report.erase("singular_values");
    shown_report.erase("per_frame");
    if (shown_report.contains("validity")) shown_report["validity"].erase("per_frame");
  }
  return shown_report;
}

/// Which frames the page holds and how: float32 when every frame fits the
/// size budget, else 16-bit positions, then every k-th frame.
struct FramePlan {
  bool quantised = false;
  std::vector<Index> shown;
  Index every = 1;
};

/// The plan within --max-mb: the fixed parts (the viewer, `index_count`
/// triangle indices, `json_bytes` of report and curves) first, then as many
/// frames as the rest holds; throws when not even the worst and last fit.
FramePlan plan_frames(const ReportScene& scene, const ReportPageOptions& options, std::size_t index_count,
                      std::size_t json_bytes, Index worst_t) {
  const ReportAssets& assets = report_assets();
  const Index n = scene.decoded.rows(), T = scene.decoded.cols() / 3, cv = scene.cage_vertices.rows();
  const bool with_original = scene.original.size() > 0;
  // Size: fixed parts, then per frame. Base64 turns 3 bytes into 4.
  const auto b64 = [](double bytes) { return bytes * 4.0 / 3.0 + 4.0; };
  const double fixed = b64(static_cast<double>(assets.three_module.size())) +
                       b64(static_cast<double>(assets.orbit_controls.size())) +
                       static_cast<double>(assets.page_js.size() + assets.page_css.size()) +
                       b64(4.0 * static_cast<double>(index_count)) + static_cast<double>(json_bytes) + 16384.0;
  const double dn = static_cast<double>(n), dcv = static_cast<double>(cv);
  const double per_frame_f32 = b64(12 * dn + (with_original ? 12 * dn + 4 * dn : 0) + 12 * dcv);
  const double per_frame_q = b64(6 * dn + (with_original ? 3 * dn + 4 * dn : 0) + 12 * dcv);
  const double budget = options.max_mb * 1e6 - fixed;
  FramePlan plan;
  plan.quantised = static_cast<double>(T) * per_frame_f32 > budget;
  const Index fit = static_cast<Index>(std::floor(budget / (plan.quantised ? per_frame_q : per_frame_f32)));
  // Frames in the page: all, or every k-th with the worst and the last.
  for (Index k = 1; k <= T; ++k) {
    std::set<Index> s;
    for (Index t = 0; t < T; t += k) s.insert(t);
    s.insert(T - 1);
    s.insert(worst_t);
    if (static_cast<Index>(s.size()) <= fit || k == T) {
      plan.shown.assign(s.begin(), s.end());
      plan.every = k;
      break;
    }
  }
  if (static_cast<Index>(plan.shown.size()) > std::max<Index>(fit, 0))
    throw InvalidInputError(fmt::format("report: --max-mb {:g} cannot hold even {} frames of {} points",
                                        options.max_mb, plan.shown.size(), n));
  return plan;
}

/// The decoded positions of the frames shown: their block, its encoding
/// (`positions` of the page's data) and the coordinates as the page has them.
struct PositionBlock {
  nlohmann::json encoding;
  std::vector<float> dequantised;
  std::string block;
};

/// Float32 positions, exact to float.
PositionBlock f32_positions(const Eigen::MatrixXd& decoded, const std::vector<Index>& shown) {
  const Index n = decoded.rows(), S = static_cast<Index>(shown.size());
  const std::size_t N3 = static_cast<std::size_t>(n) * 3;
  PositionBlock p;
  p.dequantised.resize(N3 * static_cast<std::size_t>(S));
  for (Index s = 0; s < S; ++s)
    for (Index i = 0; i < n; ++i)
      for (Index a = 0; a < 3; ++a)
        p.dequantised[static_cast<std::size_t>(s) * N3 + static_cast<std::size_t>(3 * i + a)] =
            static_cast<float>(decoded(i, 3 * shown[s] + a));
  p.encoding = {{"encoding", "f32"}, {"tolerance", 0.0}};
  p.block = block("bin-decoded", p.dequantised);
  return p;
}

/// 16 bits a coordinate over the range of the frames shown.
PositionBlock i16_positions(const Eigen::MatrixXd& decoded, const std::vector<Index>& shown) {
  const Index n = decoded.rows(), S = static_cast<Index>(shown.size());
  const std::size_t N3 = static_cast<std::size_t>(n) * 3;
  PositionBlock p;
  p.dequantised.resize(N3 * static_cast<std::size_t>(S));
  double lo[3], step[3];
  for (Index a = 0; a < 3; ++a) {
    double mn = std::numeric_limits<double>::infinity(), mx = -mn;
    for (const Index t : shown) {
      mn = std::min(mn, decoded.col(3 * t + a).minCoeff());
      mx = std::max(mx, decoded.col(3 * t + a).maxCoeff());
    }
    lo[a] = mn;
    step[a] = mx > mn ? (mx - mn) / 65534.0 : 1.0;
  }
  std::vector<std::int16_t> q(N3 * static_cast<std::size_t>(S));
  for (Index s = 0; s < S; ++s)
    for (Index i = 0; i < n; ++i)
      for (Index a = 0; a < 3; ++a) {
        const std::size_t k = static_cast<std::size_t>(s) * N3 + static_cast<std::size_t>(3 * i + a);
        const double v = std::round((decoded(i, 3 * shown[s] + a) - lo[a]) / step[a]);
        q[k] = static_cast<std::int16_t>(std::clamp(v, 0.0, 65534.0) - 32767.0);
        p.dequantised[k] = static_cast<float>((static_cast<double>(q[k]) + 32767.0) * step[a] + lo[a]);
      }
  const double tol = 0.5 * std::max({step[0], step[1], step[2]});
  p.encoding = {{"encoding", "i16"}, {"offset", {lo[0], lo[1], lo[2]}}, {"step", {step[0], step[1], step[2]}},
                {"tolerance", tol}};
  p.block = block("bin-decoded", q);
  return p;
}

/// The input frames shown, as float32 (`encoding` f32), or, beside 16-bit
/// positions, as the page's decoded plus an 8-bit residual scaled per frame
/// (res8). Appends the block to `blocks` and returns the encoding.
nlohmann::json original_block(const Eigen::MatrixXd& original, const std::vector<Index>& shown, bool quantised,
                              const std::vector<float>& dequantised, std::string& blocks) {
  const Index n = original.rows(), S = static_cast<Index>(shown.size());
  const std::size_t N3 = static_cast<std::size_t>(n) * 3;
  if (!quantised) {
    std::vector<float> o(N3 * static_cast<std::size_t>(S));
    for (Index s = 0; s < S; ++s)
      for (Index i = 0; i < n; ++i)
        for (Index a = 0; a < 3; ++a)
          o[static_cast<std::size_t>(s) * N3 + static_cast<std::size_t>(3 * i + a)] =
              static_cast<float>(original(i, 3 * shown[s] + a));
    blocks += block("bin-original", o);
    return {{"encoding", "f32"}};
  }
  std::vector<std::int8_t> r(N3 * static_cast<std::size_t>(S));
  nlohmann::json scale = nlohmann::json::array();
  for (Index s = 0; s < S; ++s) {
    const std::size_t base = static_cast<std::size_t>(s) * N3;
    double mx = 0;
    for (Index i = 0; i < n; ++i)
      for (Index a = 0; a < 3; ++a)
        mx = std::max(mx, std::abs(original(i, 3 * shown[s] + a) - dequantised[base + static_cast<std::size_t>(3 * i + a)]));
    const double k = mx > 0 ? mx / 127.0 : 1.0;
    for (Index i = 0; i < n; ++i)
      for (Index a = 0; a < 3; ++a) {
        const std::size_t j = base + static_cast<std::size_t>(3 * i + a);
        const double v = std::round((original(i, 3 * shown[s] + a) - dequantised[j]) / k);
        r[j] = static_cast<std::int8_t>(std::clamp(v, -127.0, 127.0));
      }
    scale.push_back(k);
  }
  blocks += block("bin-original", r);
  return {{"encoding", "res8"}, {"scale", scale}};
}

/// The error of every point in the frames shown, float32.
std::string error_block(const Eigen::MatrixXd& E, const std::vector<Index>& shown) {
  const Index n = E.rows(), S = static_cast<Index>(shown.size());
  std::vector<float> e(static_cast<std::size_t>(n * S));
  for (Index s = 0; s < S; ++s)
    for (Index i = 0; i < n; ++i) e[static_cast<std::size_t>(s * n + i)] = static_cast<float>(E(i, shown[s]));
  return block("bin-error", e);
}

/// The cage vertices of the frames shown, float32.
std::string cage_block(const Eigen::MatrixXd& cage_vertices, const std::vector<Index>& shown) {
  const Index cv = cage_vertices.rows(), S = static_cast<Index>(shown.size());
  std::vector<float> c(static_cast<std::size_t>(cv * 3 * S));
  for (Index s = 0; s < S; ++s)
    for (Index i = 0; i < cv; ++i)
      for (Index a = 0; a < 3; ++a)
        c[static_cast<std::size_t>((s * cv + i) * 3 + a)] = static_cast<float>(cage_vertices(i, 3 * shown[s] + a));
  return block("bin-cage", c);
}

/// The scene's notes, then what the page left out: the quantisation of its
/// positions and the frames it skipped.
std::vector<std::string> page_notes(const ReportScene& scene, const ReportPageOptions& options, const FramePlan& plan,
                                    const nlohmann::json& positions, double unit) {
  const Index T = scene.decoded.cols() / 3, S = static_cast<Index>(plan.shown.size());
  const bool with_original = scene.original.size() > 0;
  std::vector<std::string> notes = scene.notes;
  if (plan.quantised)
    notes.push_back(fmt::format("Positions are quantised to 16 bits a coordinate in this page (to within {:.2g} scene "
                                "units, {:.2g} of the diagonal){}; the errors, colours and curves come from the "
                                "unquantised frames.",
                                positions["tolerance"].get<double>(), positions["tolerance"].get<double>() / unit,
                                with_original ? ", and the original is stored as the decoded plus an 8-bit residual "
                                                "scaled per frame"
                                              : ""));
  if (S < T)
    notes.push_back(fmt::format("The page holds {} of the {} frames (every {}th, the last and the worst) to stay "
                                "under {:g} MB; the curves cover every frame.",
                                S, T, plan.every, options.max_mb));
  return notes;
}

/// What the page is made of (`page` of its data, and the page's info).
nlohmann::json page_info(const ReportScene& scene, const ReportPageOptions& options, const FramePlan& plan) {
  const bool with_original = scene.original.size() > 0;
  return {{"frames", scene.decoded.cols() / 3},
          {"frames_in_page", static_cast<Index>(plan.shown.size())},
          {"points", scene.decoded.rows()},
          {"triangles", scene.faces.rows()},
          {"cage_vertices", scene.cage_vertices.rows()},
          {"positions", plan.quantised ? "int16 (original: decoded + 8-bit residual)" : "float32"},
          {"errors", with_original ? "float32, from the unquantised frames" : "none (no input frames)"},
          {"three.js", std::string(report_assets().three_version)},
          {"max_mb", options.max_mb}};
}

/// The data the page's script reads (the `cager-data` JSON element).
struct PageData {
  std::vector<std::string> notes;
  double unit = 1.0;
  nlohmann::json positions, original, curves, shown_report, info;
};

nlohmann::json page_data(const ReportScene& scene, const ErrorMatrix& err, const FramePlan& plan, const PageData& d) {
  const bool with_original = scene.original.size() > 0;
  const Index T = scene.decoded.cols() / 3;
  return {{"title", scene.title},
          {"source", scene.source},
          {"notes", d.notes},
          {"diagonal", d.unit},
          {"fps", scene.fps > 0 ? scene.fps : 24.0},
          {"start_frame", scene.start_frame},
          {"frames_total", T},
          {"points", scene.decoded.rows()},
          {"cage_vertices", scene.cage_vertices.rows()},
          {"shown", plan.shown},
          {"positions", d.positions},
          {"original", d.original},
          {"has_error", with_original},
          {"error_max", with_original ? err.E(err.worst_i, err.worst_t) : 0.0},
          {"error_p99", err.p99},
          {"worst", with_original ? nlohmann::json{{"frame", err.worst_t}, {"vertex", err.worst_i},
                                                   {"error", err.E(err.worst_i, err.worst_t)}}
                                  : nlohmann::json()},
          {"curves", d.curves},
          {"report", d.shown_report},
          {"page", d.info}};
}

/// The page: the styles, the data, the binary blocks, then three.js as data:
/// URLs in an import map and the viewer's module.
std::string page_html(const std::string& title, const nlohmann::json& data, const std::string& blocks) {
  const ReportAssets& assets = report_assets();
  const std::string importmap =
      "{\"imports\":{\"three\":\"data:text/javascript;base64," +
      base64(assets.three_module.data(), assets.three_module.size()) +
      "\",\"three/addons/controls/OrbitControls.js\":\"data:text/javascript;base64," +
      base64(assets.orbit_controls.data(), assets.orbit_controls.size()) + "\"}}";
  std::string html;
  html.reserve(blocks.size() + importmap.size() + 1000000);
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
          "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>cager report: " +
          html_escape(title) + "</title>\n<style>\n";
  html += assets.page_css;
  html += "</style>\n</head>\n<body>\n<noscript>This page needs JavaScript (and WebGL) for its viewer.</noscript>\n";
  html += "<script type=\"application/json\" id=\"cager-data\">" + script_json(data) + "</script>\n";
  html += blocks;
  html += "<script type=\"importmap\">" + importmap + "</script>\n<script type=\"module\">\n";
  html += assets.page_js;
  html += "</script>\n</body>\n</html>\n";
  return html;
}

}  // namespace

ReportPage render_report_page(const ReportScene& scene, const ReportPageOptions& options) {
  require_report_viewer();
  check_scene(scene);
  const bool with_original = scene.original.size() > 0;
  const double diag = scene.diagonal > 0 ? scene.diagonal : bounding_box_diagonal(scene.decoded.leftCols(3));
  PageData d;
  d.unit = diag > 0 ? diag : 1.0;

  const ErrorMatrix err = error_matrix(scene);
  d.curves = report_curves(scene, err, d.unit);
  d.shown_report = shown_report_of(scene.report);

  const std::vector<std::uint32_t> faces = index_bytes(scene.faces), cage_faces = index_bytes(scene.cage_faces);
  const FramePlan plan = plan_frames(scene, options, faces.size() + cage_faces.size(),
                                     d.shown_report.dump().size() + d.curves.dump().size(), err.worst_t);

  PositionBlock positions =
      plan.quantised ? i16_positions(scene.decoded, plan.shown) : f32_positions(scene.decoded, plan.shown);
  std::string blocks = std::move(positions.block);
  d.positions = std::move(positions.encoding);
  d.notes = page_notes(scene, options, plan, d.positions, d.unit);
  if (with_original) {
    d.original = original_block(scene.original, plan.shown, plan.quantised, positions.dequantised, blocks);
    blocks += error_block(err.E, plan.shown);
  }
  blocks += block("bin-faces", faces);
  blocks += block("bin-cage-faces", cage_faces);
  blocks += cage_block(scene.cage_vertices, plan.shown);

  d.info = page_info(scene, options, plan);
  std::string html = page_html(scene.title, page_data(scene, err, plan, d), blocks);
  nlohmann::json info = std::move(d.info);
  info["bytes"] = html.size();
  return {std::move(html), std::move(info)};
}

namespace {

std::string cell(const nlohmann::json& v, const char* format = "{:.3g}") {
  if (v.is_number()) return fmt::format(fmt::runtime(format), v.get<double>());
  if (v.is_string()) return html_escape(v.get<std::string>());
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return "-";
}

std::string read_file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::string render_index_page(const std::string& title, const std::string& intro,
                              const std::vector<IndexEntry>& entries, const std::vector<std::string>& svg_files) {
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + html_escape(title) +
                  "</title>\n<style>\n"
                  "body{font:14px/1.45 system-ui,sans-serif;margin:20px;color:#1d2430}"
                  "table{border-collapse:collapse;font-size:12px}"
                  "td,th{border-bottom:1px solid #d8dde6;padding:3px 10px 3px 0;text-align:right}"
                  "td:first-child,td:nth-child(2),th:first-child,th:nth-child(2){text-align:left}"
                  ".plots{display:flex;flex-wrap:wrap;gap:12px}.plots svg{max-width:100%;height:auto;"
                  "border:1px solid #d8dde6;background:#fff}\n"
                  "</style>\n</head>\n<body>\n<h1>" + html_escape(title) + "</h1>\n<p>" + html_escape(intro) + "</p>\n";
  h += "<table>\n<tr><th>dataset</th><th>run</th><th>report</th><th>points</th><th>frames</th><th>cage V</th>"
       "<th>L2 mean</th><th>L2 max</th><th>Linf max</th><th>jitter ratio</th><th>cond F</th>"
       "<th>outside max</th><th>folded max</th><th>encode ms</th></tr>\n";
  for (const IndexEntry& e : entries) {
    const nlohmann::json& r = e.report;
    auto get = [&](const char* k) { return r.is_object() && r.contains(k) ? r[k] : nlohmann::json(); };
    const nlohmann::json v = get("validity");
    const nlohmann::json t = get("timings_ms");
    h += "<tr><td>" + html_escape(e.name) + "</td><td>" + html_escape(e.config) + "</td><td>" +
         (e.href.empty() ? (r.is_object() && r.contains("failed") ? "failed" : "-")
                         : "<a href=\"" + html_escape(e.href) + "\">open</a>") +
         "</td><td>" + cell(get("points"), "{:.0f}") + "</td><td>" + cell(get("frames"), "{:.0f}") + "</td><td>" +
         cell(get("cage_vertices"), "{:.0f}") + "</td><td>" + cell(get("l2_mean")) + "</td><td>" +
         cell(get("l2_max")) + "</td><td>" + cell(get("linf_max")) + "</td><td>" + cell(get("jitter_ratio")) +
         "</td><td>" + cell(get("cond_F")) + "</td><td>" +
         cell(v.is_object() && v.contains("outside_max") ? v["outside_max"] : nlohmann::json(), "{:.0f}") +
         "</td><td>" + cell(v.is_object() && v.contains("folded_max") ? v["folded_max"] : nlohmann::json(), "{:.0f}") +
         "</td><td>" + cell(t.is_object() && t.contains("encode") ? t["encode"] : nlohmann::json(), "{:.0f}") +
         "</td></tr>\n";
  }
  h += "</table>\n";
  if (!svg_files.empty()) {
    h += "<h2>Plots</h2>\n<div class=\"plots\">\n";
    for (const std::string& f : svg_files) {
      std::string svg = read_file_text(f);
      if (const std::size_t p = svg.find("<svg"); p != std::string::npos) svg = svg.substr(p);  // no XML prolog inline
      h += "<figure>" + svg + "</figure>\n";
    }
    h += "</div>\n";
  }
  h += "</body>\n</html>\n";
  return h;
}

}  // namespace cager::cli
