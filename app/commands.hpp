#pragma once
// One function per subcommand registers its options on the parent app; the
// work itself is a plain `run_*` function in the same file so tests and other
// commands can call it without parsing.

#include "cli_common.hpp"

#include <CLI/CLI.hpp>

namespace cager::cli {

void add_encode_command(CLI::App& app, GlobalOptions& global);
void add_decode_command(CLI::App& app, GlobalOptions& global);
void add_demo_command(CLI::App& app, GlobalOptions& global);
void add_bench_command(CLI::App& app, GlobalOptions& global);
/// `cager batch`, in cmd_batch.cpp.
void add_batch_command(CLI::App& app, GlobalOptions& global);
void add_coords_command(CLI::App& app, GlobalOptions& global);
void add_spectra_command(CLI::App& app, GlobalOptions& global);
#ifdef CAGER_WITH_CAGEGEN
void add_cage_command(CLI::App& app, GlobalOptions& global);
#endif
/// unpack, info and transfer.
void add_codec_commands(CLI::App& app, GlobalOptions& global);
void add_compare_command(CLI::App& app, GlobalOptions& global);
/// `cager report`, in cmd_report.cpp.
void add_report_command(CLI::App& app, GlobalOptions& global);

}  // namespace cager::cli
