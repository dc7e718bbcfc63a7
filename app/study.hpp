#pragma once
// What the study commands (compare, spectra, bench) share: the options they
// register alike and the tail that writes their results.

#include "cli_common.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

namespace cager::cli {

/// --coords, one system (mvc, green, harmonic or a weights file W.npy), and
/// --hc-resolution; encode and compare take them so.
void add_coords_options(CLI::App& cmd, std::string& coords, int& hc_resolution, const std::string& coords_help);

/// --coords as a comma-separated list of systems, and --hc-resolution
/// (spectra, bench).
void add_coords_options(CLI::App& cmd, std::vector<std::string>& coords, int& hc_resolution,
                        const std::string& coords_help);

/// The dataset a mesh belongs to: its folder's name, or the mesh's own stem
/// when it has no folder.
std::string dataset_name(const std::string& mesh);

/// The tail of every study: writes OUT/NAME.json and OUT/NAME.md, then prints
/// the Markdown after `lead`.
void write_study(const std::string& out, const std::string& name, const nlohmann::json& data, const std::string& md,
                 const GlobalOptions& global, const std::string& lead = "");

/// The end of a study's registration: the global flags and the callback that
/// runs `run(*o, global)` once the command line is parsed.
template <typename Options, typename Run>
void add_study_callback(CLI::App& cmd, GlobalOptions& global, std::shared_ptr<Options> o, Run run) {
  add_global_flags(cmd, global);
  cmd.callback([o, &global, run] { run(*o, global); });
}

}  // namespace cager::cli
