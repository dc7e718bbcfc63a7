#pragma once
// A small SVG writer for the CLI's reports: line charts (linear or log y axis,
// legend) and a flat-shaded, value-coloured projection of a triangle mesh.
// Output is plain SVG 1.1 text; no fonts or scripts beyond the viewer's default.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace cager::cli::svg {

/// One curve. Points with a non-finite y (or y <= 0 on a log axis) break the line.
struct Series {
  std::string name;
  std::vector<double> x, y;
  std::string color = "#1f77b4";
  std::string dash;       ///< SVG stroke-dasharray, empty for a solid line
  double width = 1.6;     ///< stroke width, px
};

struct ChartOptions {
  std::string title, x_label, y_label;
  bool log_y = false;
  int width = 960, height = 540;
  double log_decades = 5;  ///< log axis: span at most this many decades below the largest value
};

/// A line chart of every series on shared axes, legend on the right.
std::string line_chart(const std::vector<Series>& series, const ChartOptions& options);

struct MeshViewOptions {
  std::string title;
  std::string value_label;  ///< what the colour shows (colour bar caption)
  int width = 1100, height = 520;
};

/// Two orthographic views of the mesh (V #V by 3, F #F by 3), each face
/// filled with the colour of the mean of its vertices' values (viridis, from
/// the smallest to the largest value), drawn back to front (painter's
/// algorithm). View 1 looks along the axis of smallest extent, view 2 along
/// the middle one.
std::string mesh_views(MatrixCRef V, IndexMatrixCRef F, const Eigen::VectorXd& values,
                       const MeshViewOptions& options);

/// Viridis colour at t in [0, 1], as #rrggbb.
std::string viridis(double t);

}  // namespace cager::cli::svg
