#pragma once
// `cager compare`: the solver x regularization grid on one sequence, every
// measure tabulated (Markdown and JSON) and plotted (SVG).

#include "cli_common.hpp"
#include "cmd_encode.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace cager::cli {

struct CompareCommandOptions {
  /// Inputs and every knob but solver and regularization (those come from
  /// the grid); `encode.out` is unused.
  EncodeCommandOptions encode;
  std::string out;
  std::vector<std::string> solvers = {"lsq", "maxvol", "rectmaxvol"};
  std::vector<std::string> regs = {"none", "global", "spectral"};
  /// Solver whose cages are compared with and without spectral regularization
  /// in the displacement picture.
  std::string displacement_solver = "maxvol";
  bool png = true;  ///< also write PNGs when rsvg-convert is on the PATH
};

/// Runs the grid and writes OUT/compare.md, OUT/compare.json and the plots
/// OUT/{l2, linf, spectra, displacement}.svg. Returns compare.json's content.
nlohmann::json run_compare(const CompareCommandOptions& o, const GlobalOptions& global);

}  // namespace cager::cli
