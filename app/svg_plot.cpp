#include "svg_plot.hpp"

#include <Eigen/Geometry>
#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

namespace cager::cli::svg {

namespace {

std::string escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      default: r += c;
    }
  }
  return r;
}

std::string header(int width, int height) {
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"13\">\n"
      "<rect width=\"{0}\" height=\"{1}\" fill=\"white\"/>\n",
      width, height);
}

std::string text(double x, double y, const std::string& s, const char* anchor = "middle",
                 const char* extra = "") {
  return fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"{}\" {}>{}</text>\n", x, y, anchor,
                     extra, escape(s));
}

/// Round numbers (1, 2, 5 times a power of ten) covering [lo, hi].
std::vector<double> linear_ticks(double lo, double hi) {
  const double span = hi - lo;
  const double raw = span / 6.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p;
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * p >= raw) {
      step = f * p;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step)
    t.push_back(std::abs(v) < 1e-12 * span ? 0.0 : v);
  return t;
}

std::string tick_label(double v) {
  if (v == 0.0) return "0";
  const double a = std::abs(v);
  if (a >= 1e-3 && a < 1e5) return fmt::format("{:g}", v);
  return fmt::format("{:.0e}", v);
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

}  // namespace

std::string viridis(double t) {
  // Five anchors of matplotlib's viridis; linear in between is close enough.
  static constexpr std::array<std::array<double, 3>, 5> kAnchors = {{
      {0x44, 0x01, 0x54}, {0x3b, 0x52, 0x8b}, {0x21, 0x91, 0x8c}, {0x5e, 0xc9, 0x62}, {0xfd, 0xe7, 0x25}}};
  if (!std::isfinite(t)) t = 0.0;
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  std::array<int, 3> c{};
  for (int k = 0; k < 3; ++k)
    c[static_cast<std::size_t>(k)] = static_cast<int>(std::lround(
        kAnchors[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] * (1 - f) +
        kAnchors[static_cast<std::size_t>(i + 1)][static_cast<std::size_t>(k)] * f));
  return fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
}

namespace {

/// Whether y can be drawn on the chart's axis.
bool usable(double y, const ChartOptions& o) { return std::isfinite(y) && (!o.log_y || y > 0.0); }

/// The axes' ranges: every drawable value (log10 of y on a log axis), a log
/// axis cut to whole decades, a linear one padded.
std::pair<Range, Range> chart_ranges(const std::vector<Series>& series, const ChartOptions& o) {
  Range xr, yr;
  for (const Series& s : series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(s.x[i]) && usable(s.y[i], o)) {
        xr.add(s.x[i]);
        yr.add(o.log_y ? std::log10(s.y[i]) : s.y[i]);
      }
  if (xr.empty()) xr = {0.0, 1.0};
  if (yr.empty()) yr = {0.0, 1.0};
  if (xr.hi == xr.lo) xr.hi = xr.lo + 1.0;
  if (o.log_y) {
    // At most `log_decades` below the largest value: an exact frame (1e-16)
    // would squash every other curve; lower points run off the bottom.
    yr.lo = std::max(yr.lo, yr.hi - o.log_decades);
    yr.lo = std::floor(yr.lo);
    yr.hi = std::ceil(yr.hi);
    if (yr.hi == yr.lo) yr.hi += 1.0;
  } else {
    if (yr.hi == yr.lo) yr.hi = yr.lo + (yr.lo == 0 ? 1.0 : std::abs(yr.lo) * 0.1);
    const double pad = 0.05 * (yr.hi - yr.lo);
    yr.hi += pad;
    if (yr.lo >= 0 && yr.lo - pad < 0) yr.lo = 0;
    else yr.lo -= pad;
  }
  return {xr, yr};
}

}  // namespace

std::string line_chart(const std::vector<Series>& series, const ChartOptions& o) {
  const double left = 80, right = 230, top = 44, bottom = 58;
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  const std::pair<Range, Range> ranges = chart_ranges(series, o);
  const Range& xr = ranges.first;
  const Range& yr = ranges.second;
  auto X = [&](double x) { return left + (x - xr.lo) / (xr.hi - xr.lo) * pw; };
  auto Y = [&](double y) {
    const double v = o.log_y ? std::log10(y) : y;
    return top + ph - (v - yr.lo) / (yr.hi - yr.lo) * ph;
  };

  std::string svg = header(o.width, o.height);
  svg += text(left + pw / 2, 26, o.title, "middle", "font-size=\"16\" font-weight=\"bold\"");
  // Grid and ticks.
  std::vector<double> yt;
  if (o.log_y) {
    const bool few = yr.hi - yr.lo <= 2;
    for (double e = yr.lo; e <= yr.hi + 1e-9; e += 1.0)
      for (double f : few ? std::vector<double>{1, 2, 5} : std::vector<double>{1}) {
        const double v = f * std::pow(10.0, e);
        if (std::log10(v) <= yr.hi + 1e-9) yt.push_back(v);
      }
  } else {
    yt = linear_ticks(yr.lo, yr.hi);
  }
  for (double v : yt) {
    const double y = Y(v);
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e3e3e3\"/>\n",
                       left, y, left + pw, y);
    svg += text(left - 6, y + 4, tick_label(v), "end");
  }
  for (double v : linear_ticks(xr.lo, xr.hi)) {
    const double x = X(v);
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e3e3e3\"/>\n",
                       x, top, x, top + ph);
    svg += text(x, top + ph + 18, tick_label(v));
  }
  svg += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#444\"/>\n",
                     left, top, pw, ph);
  svg += text(left + pw / 2, o.height - 14, o.x_label);
  svg += fmt::format("<text x=\"18\" y=\"{:.1f}\" text-anchor=\"middle\" transform=\"rotate(-90 18 {:.1f})\">{}</text>\n",
                     top + ph / 2, top + ph / 2, escape(o.y_label + (o.log_y ? " (log scale)" : "")));

  // Curves, clipped to the plot area.
  svg += fmt::format("<clipPath id=\"plot\"><rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\"/></clipPath>\n"
                     "<g clip-path=\"url(#plot)\" fill=\"none\" stroke-linejoin=\"round\">\n",
                     left, top, pw, ph);
  for (const Series& s : series) {
    const std::string style =
        fmt::format("stroke=\"{}\" stroke-width=\"{}\"{}", s.color, s.width,
                    s.dash.empty() ? std::string() : " stroke-dasharray=\"" + s.dash + "\"");
    std::string points;
    auto flush = [&] {
      if (!points.empty()) svg += "<polyline " + style + " points=\"" + points + "\"/>\n";
      points.clear();
    };
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !usable(s.y[i], o)) {
        flush();
        continue;
      }
      points += fmt::format("{:.1f},{:.1f} ", X(s.x[i]), Y(s.y[i]));
    }
    flush();
  }
  svg += "</g>\n";

  // Legend.
  double ly = top + 8;
  for (const Series& s : series) {
    const double lx = left + pw + 16;
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-width=\"{}\"{}/>\n",
                       lx, ly, lx + 34, ly, s.color, s.width + 0.6,
                       s.dash.empty() ? std::string() : " stroke-dasharray=\"" + s.dash + "\"");
    svg += text(lx + 42, ly + 4, s.name, "start");
    ly += 20;
  }
  svg += "</svg>\n";
  return svg;
}

std::string mesh_views(MatrixCRef V, IndexMatrixCRef F, const Eigen::VectorXd& values,
                       const MeshViewOptions& o) {
  const double top = 60, bar = 110, gap = 20;
  const double panel_w = (o.width - bar - 3 * gap) / 2.0, panel_h = o.height - top - 40;
  std::string svg = header(o.width, o.height);
  svg += text(o.width / 2.0, 26, o.title, "middle", "font-size=\"16\" font-weight=\"bold\"");
  svg += text(o.width / 2.0, 46, "colour: " + o.value_label, "middle");
  if (V.rows() == 0 || F.rows() == 0) return svg + "</svg>\n";

  double vlo = values.size() ? values.minCoeff() : 0.0, vhi = values.size() ? values.maxCoeff() : 1.0;
  if (!(vhi > vlo)) vhi = vlo + 1.0;
  const Eigen::RowVector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
  const Eigen::RowVector3d extent = hi - lo;
  std::array<int, 3> axes = {0, 1, 2};  // sorted by extent, smallest first
  std::sort(axes.begin(), axes.end(), [&](int a, int b) { return extent(a) < extent(b); });
  const char* names = "xyz";

  for (int view = 0; view < 2; ++view) {
    // Look along `depth`; the largest remaining extent goes across.
    const int depth = axes[static_cast<std::size_t>(view)];
    int u = -1, w = -1;
    for (int a : {axes[2], axes[1], axes[0]})
      if (a != depth) (u < 0 ? u : w) = a;
    const double ox = gap + view * (panel_w + gap), oy = top;
    const double scale = 0.94 * std::min(panel_w / std::max(extent(u), 1e-300), panel_h / std::max(extent(w), 1e-300));
    const double cx = ox + panel_w / 2, cy = oy + panel_h / 2;
    const double mu = (lo(u) + hi(u)) / 2, mw = (lo(w) + hi(w)) / 2;
    auto sx = [&](Index i) { return cx + (V(i, u) - mu) * scale; };
    auto sy = [&](Index i) { return cy - (V(i, w) - mw) * scale; };

    // Painter's algorithm: farthest faces first (depth axis points at the viewer).
    std::vector<Index> order(static_cast<std::size_t>(F.rows()));
    std::iota(order.begin(), order.end(), Index{0});
    Eigen::VectorXd fdepth(F.rows());
    for (Index f = 0; f < F.rows(); ++f)
      fdepth(f) = (V(F(f, 0), depth) + V(F(f, 1), depth) + V(F(f, 2), depth)) / 3.0;
    std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return fdepth(a) < fdepth(b); });

    svg += "<g stroke=\"#222\" stroke-width=\"0.35\" stroke-opacity=\"0.6\" stroke-linejoin=\"round\">\n";
    for (Index f : order) {
      const Eigen::RowVector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
      const Eigen::RowVector3d n = (b - a).cross(c - a).normalized();
      const double value = (values.size() == V.rows())
                               ? (values(F(f, 0)) + values(F(f, 1)) + values(F(f, 2))) / 3.0
                               : vlo;
      // Mild shading keeps the shape readable without hiding the colour.
      const double shade = 0.7 + 0.3 * std::abs(n(depth));
      const std::string base = viridis((value - vlo) / (vhi - vlo));
      const int r = std::stoi(base.substr(1, 2), nullptr, 16), g = std::stoi(base.substr(3, 2), nullptr, 16),
                bl = std::stoi(base.substr(5, 2), nullptr, 16);
      svg += fmt::format("<polygon points=\"{:.1f},{:.1f} {:.1f},{:.1f} {:.1f},{:.1f}\" fill=\"#{:02x}{:02x}{:02x}\"/>\n",
                         sx(F(f, 0)), sy(F(f, 0)), sx(F(f, 1)), sy(F(f, 1)), sx(F(f, 2)), sy(F(f, 2)),
                         static_cast<int>(r * shade), static_cast<int>(g * shade), static_cast<int>(bl * shade));
    }
    svg += "</g>\n";
    svg += text(ox + panel_w / 2, o.height - 14,
                fmt::format("view along {} ({} across, {} up)", names[depth], names[u], names[w]));
  }

  // Colour bar.
  const double bx = o.width - bar + 10, by = top + 20, bh = panel_h - 40;
  svg += "<defs><linearGradient id=\"viridis\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">\n";
  for (int k = 0; k <= 8; ++k)
    svg += fmt::format("<stop offset=\"{:.3f}\" stop-color=\"{}\"/>\n", k / 8.0, viridis(k / 8.0));
  svg += "</linearGradient></defs>\n";
  svg += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"18\" height=\"{:.1f}\" fill=\"url(#viridis)\" stroke=\"#444\"/>\n",
                     bx, by, bh);
  for (int k = 0; k <= 4; ++k) {
    const double v = vlo + (vhi - vlo) * k / 4.0;
    svg += text(bx + 24, by + bh - bh * k / 4.0 + 4, fmt::format("{:.2e}", v), "start", "font-size=\"11\"");
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace cager::cli::svg
