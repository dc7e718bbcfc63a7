#pragma once
// Shared pieces of the command line: global flags, progress display,
// resource usage, atomic JSON output. Never included by the library.

#include <cager/io/output_set.hpp>
#include <cager/types.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cager/timer.hpp>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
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

/// A progress callback for the library's long stages, on stderr (nothing when
/// quiet): a bar with the percentage and the elapsed time on a terminal; on
/// anything else, plain lines at each quarter of a stage that has run for over
/// a second, and one line when it ends.
ProgressCallback make_progress(const GlobalOptions& global);

/// The wall clock of one command run, split into named stages. Each stage is
/// timed; one that runs past a second without progress of its own shows its
/// elapsed time on stderr (a ticking line on a terminal, a line when it ends
/// otherwise), so no long phase is silent. The stages and "other" (what ran
/// between them) add up to "total", the wall time since the clock started.
class RunClock {
 public:
  explicit RunClock(const GlobalOptions& global);
  ~RunClock();
  RunClock(const RunClock&) = delete;
  RunClock& operator=(const RunClock&) = delete;

  /// Runs `f()` as stage `name` (a name used twice adds up) and returns its result.
  template <class Fn>
  decltype(auto) stage(const std::string& name, Fn&& f) {
    begin(name);
    struct End {
      RunClock* clock;
      ~End() { clock->end(); }
    } end_guard{this};
    return std::forward<Fn>(f)();
  }
  /// The library's progress callback (as make_progress), sharing the terminal
  /// line with the stage display.
  ProgressCallback progress();
  /// Starts stage `name` by hand (for a stage that is not one expression);
  /// stop() ends it. stage() is the same, exception-safe.
  void start(const std::string& name) { begin(name); }
  void stop() { end(); }
  /// Milliseconds of stage `name` so far (0 if it never ran).
  double ms(const std::string& name) const;
  /// Wall time since the clock started, milliseconds.
  double total_ms() const;
  /// {"<stage>": ms, ..., "other": ms, "total": ms}, stages in the order they first ran.
  nlohmann::json json() const;
  /// One line: "read 23 ms, encode 380 ms, ..., total 512 ms".
  std::string line() const;

 private:
  void begin(const std::string& name);
  void end();
  struct State;
  std::shared_ptr<State> state_;
  std::thread ticker_;
};

/// Peak resident set size of this process, MiB.
double peak_rss_mb();

/// Prints to stdout unless quiet.
void say(const GlobalOptions& global, const std::string& text);

/// Writes JSON (indented) to a file atomically.
void write_json(const std::string& path, const nlohmann::json& j);
/// Reads a JSON file; a missing or malformed one is an error naming it.
nlohmann::json read_json(const std::string& path);

/// Writes text to a file atomically.
void write_text(const std::string& path, const std::string& text);

/// Reserves a sequence output (`-o` of decode, transfer, unpack) in `outputs`
/// after checking its format (InvalidInputError listing the supported ones);
/// a folder of OBJ frames is staged whole, to be swapped in at commit.
/// Returns the path to write it to (a folder's ends in '/').
std::string stage_sequence_output(OutputSet& outputs, const std::string& path);

/// Reserves a mesh output (OBJ): InvalidInputError unless it ends in .obj.
std::string stage_obj_output(OutputSet& outputs, const std::string& path, const std::string& option);

/// One warning for each stale temporary the output set could not remove.
void warn_unremovable(const OutputSet& outputs, Warnings& warnings);

/// Milliseconds since `start` (the library's stage clock).

/// Creates a directory (and parents); IoError on failure.
void make_directory(const std::string& dir);

}  // namespace cager::cli
