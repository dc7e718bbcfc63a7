#pragma once
// The files `cager report` writes into its page, embedded at build time by
// cmake/EmbedWebAssets.cmake (a generated source in the build folder).

#include <string_view>

namespace cager::cli {

struct ReportAssets {
  std::string_view page_js;         ///< web/report.js, an ES module importing "three"
  std::string_view page_css;        ///< web/report.css
  std::string_view three_module;    ///< three/build/three.module.min.js ("" when not installed)
  std::string_view orbit_controls;  ///< three/examples/jsm/controls/OrbitControls.js
  std::string_view three_version;   ///< "" when three is not installed
};

const ReportAssets& report_assets();

}  // namespace cager::cli
