#pragma once
// The HTML pages of `cager report`: one self-contained page per animation (a
// three.js viewer embedded at build time, the data as base64 blocks), and the
// index page `compare` and `bench` write over their runs.

#include <cager/mesh.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace cager::cli {

/// What one report page shows. Sequences are n by 3T (frame t in columns
/// [3t, 3t+3)), as everywhere in cager.
struct ReportScene {
  std::string title;   ///< the page's heading (a dataset or file name)
  std::string source;  ///< where it came from (the encode folder or .cager file)
  Eigen::MatrixXi faces;     ///< #F by 3 triangles of the animated mesh
  Eigen::MatrixXd decoded;   ///< #P by 3T, rebuilt from the cages
  Eigen::MatrixXd original;  ///< #P by 3T input frames, or empty (no error shown)
  Eigen::MatrixXi cage_faces;      ///< #CF by 3
  Eigen::MatrixXd cage_vertices;   ///< #C by 3T, the cage of every frame
  double diagonal = 0;  ///< the unit of the errors (report.json `diagonal`); 0: of decoded's first frame
  double fps = 24.0, start_frame = 0.0;
  nlohmann::json report;           ///< report.json, or null
  std::vector<std::string> notes;  ///< shown under the heading
};

struct ReportPageOptions {
  /// The page stays under this size (10^6 bytes): positions are quantised,
  /// then frames subsampled, never the errors and curves.
  double max_mb = 9.5;
};

struct ReportPage {
  std::string html;
  nlohmann::json info;  ///< encoding, frames shown, bytes (also in the page)
};

/// The page. Throws InvalidInputError when three.js was not embedded at build
/// time (naming the package and the install command), or when the sizes disagree.
ReportPage render_report_page(const ReportScene& scene, const ReportPageOptions& options = {});

/// True when the build embedded three.js (else render_report_page throws).
bool report_viewer_available();

/// InvalidInputError naming the missing package and the install command when
/// this build has no three.js, so that a command asked for a page fails
/// before its work.
void require_report_viewer();

/// One row of an index page.
struct IndexEntry {
  std::string name;          ///< dataset
  std::string config;        ///< e.g. "maxvol:spectral" or "mvc maxvol:none"
  std::string href;          ///< link to the run's report page ("" when none)
  nlohmann::json report;     ///< the run's report (its scalars are tabulated)
};

/// An index page: a table of runs with links to their pages, the plots
/// inlined (SVG files, read and embedded), and free text on top.
std::string render_index_page(const std::string& title, const std::string& intro,
                              const std::vector<IndexEntry>& entries,
                              const std::vector<std::string>& svg_files);

/// Standard base64 of bytes.
std::string base64(const void* data, std::size_t bytes);

}  // namespace cager::cli
