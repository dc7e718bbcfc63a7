#pragma once
// Shared pieces of the command line: global flags, progress display,
// resource usage, atomic JSON output. Never included by the library.

#include <cager/types.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "../src/internal/output_set.hpp"

#include <chrono>
#include <string>
#include <vector>

namespace cager::cli {

/// Flags every subcommand accepts.
struct GlobalOptions {
  int threads = 0;     ///< 0: all cores
  bool quiet = false;  ///< no progress, no summary
  bool strict = false; ///< every warning is an error (exit 1, no output written)
};

/// The warnings of one run. A warning is a usable result with a caveat a user
/// must see (a cage that does not enclose the mesh, an ill-conditioned fit, a
/// missed error budget): printed on stderr as `cager: warning: ...` when it is
/// raised, kept for the run's JSON report (`warnings`). Under --strict, warn()
/// throws instead, before any output is written.
class Warnings {
 public:
  explicit Warnings(const GlobalOptions& global) : global_(&global) {}
  /// Raises one warning (throws StrictError under --strict).
  void warn(const std::string& text);
  const std::vector<std::string>& list() const { return list_; }
  bool empty() const { return list_.empty(); }
  /// The list as a JSON array of strings.
  nlohmann::json json() const;

 private:
  const GlobalOptions* global_;
  std::vector<std::string> list_;
};

/// CLI11 checks whose message reads "must be a positive number, got 0"
/// (CLI11's own print the range as 0 to 1.79e308 written out in full).
CLI::Validator positive_number();
CLI::Validator non_negative_number();

/// Adds --threads and --quiet to a (sub)command.
void add_global_flags(CLI::App& app, GlobalOptions& global);
/// Applies --threads (OpenMP and Eigen); the only place that sets threads.
void apply_threads(const GlobalOptions& global);

/// A progress callback drawing one line per stage on stderr (nothing when quiet
/// or when stderr is not a terminal, except a line per finished stage).
ProgressCallback make_progress(const GlobalOptions& global);

/// Peak resident set size of this process, MiB.
double peak_rss_mb();

/// Prints to stdout unless quiet.
void say(const GlobalOptions& global, const std::string& text);

/// Writes JSON (indented) to a file atomically.
void write_json(const std::string& path, const nlohmann::json& j);

/// Writes text to a file atomically.
void write_text(const std::string& path, const std::string& text);

/// Reserves a sequence output (`-o` of decode, transfer, unpack) in `outputs`
/// after checking its format (InvalidInputError listing the supported ones);
/// a folder of OBJ frames is staged whole, to be swapped in at commit.
/// Returns the path to write it to (a folder's ends in '/').
std::string stage_sequence_output(internal::OutputSet& outputs, const std::string& path);

/// Reserves a mesh output (OBJ): InvalidInputError unless it ends in .obj.
std::string stage_obj_output(internal::OutputSet& outputs, const std::string& path, const std::string& option);

/// One warning for each stale temporary the output set could not remove.
void warn_unremovable(const internal::OutputSet& outputs, Warnings& warnings);

/// Milliseconds since `start`.
double ms_since(std::chrono::steady_clock::time_point start);

/// Creates a directory (and parents); IoError on failure.
void make_directory(const std::string& dir);

}  // namespace cager::cli
