#pragma once
// The files `cager report` writes into its page, embedded at build time by
// cmake/EmbedWebAssets.cmake (a generated source in the build folder).

#include <string>

namespace cager::cli {

struct ReportAssets {
  std::string page_js;         ///< web/report.js, an ES module importing "three"
  std::string page_css;        ///< web/report.css
  std::string three_module;    ///< three/build/three.module.min.js ("" when not installed)
  std::string orbit_controls;  ///< three/examples/jsm/controls/OrbitControls.js
  std::string three_version;   ///< "" when three is not installed
};

const ReportAssets& report_assets();

}  // namespace cager::cli
