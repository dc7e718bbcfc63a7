#pragma once
// `cager report`: one self-contained HTML page of an animation, its cage and
// its error in 3D; and the index pages of `compare` and `bench`.

#include "cli_common.hpp"
#include "report_page.hpp"

#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace cager::cli {

struct ReportCommandOptions {
  std::string input;   ///< an encode output folder or a .cager file
  std::string out;     ///< the page (default: DIR/report.html, or NAME.html beside NAME.cager)
  std::string mesh;    ///< instead of report.json's `inputs.mesh`
  std::string frames;  ///< instead of report.json's `inputs.frames`; for a .cager file, the input frames
  double max_mb = ReportPageOptions{}.max_mb;
};

/// Reads the animation (an encode folder: its inputs and its cages decoded
/// through the library; a .cager file: decoded alone, against --frames when
/// given), writes the page. Returns the page's `info`, with `path` and `ms`.
nlohmann::json run_report(const ReportCommandOptions& o, const GlobalOptions& global);

/// The page of one in-memory encode (a run of `compare`): the input frames,
/// the frames its cages rebuild (F times the cages) and its report. Returns
/// the page's path relative to `dir`.
std::string write_run_report(const std::string& dir, const std::string& name, const Sequence& input,
                             const Mesh& mesh, const Mesh& cage, const EncodeResult& result,
                             const nlohmann::json& report);

/// `compare`'s index.html in OUT: the runs of compare.json (`settings`,
/// linked through their `report_html`) and the plots it lists, inlined.
void write_compare_index(const std::string& out, const nlohmann::json& compare, const GlobalOptions& global);

/// `bench`'s index.html in OUT: a report.html in every encode folder under
/// OUT (when this build has three.js) and a table linking them.
void write_runs_index(const std::string& out, const std::string& title, const GlobalOptions& global);

void add_report_command(CLI::App& app, GlobalOptions& global);

}  // namespace cager::cli
