#include "cli_common.hpp"

#include <cager/errors.hpp>

#include <Eigen/Core>
#include <fmt/core.h>
#include <omp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>


#include <cager/io/sequence_io.hpp>

namespace cager::cli {

namespace {
CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& value) -> std::string {
        double x = 0;
        std::size_t used = 0;
        try {
          x = std::stod(value, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        const char* want = allow_zero ? "a number >= 0" : "a positive number";
        if (used != value.size() || !std::isfinite(x)) return std::string("must be ") + want + ", got " + value;
        if (allow_zero ? x < 0 : x <= 0) return std::string("must be ") + want + ", got " + value;
        return {};
      },
      allow_zero ? "NONNEGATIVE" : "POSITIVE");
}
}  // namespace

CLI::Validator positive_number() { return number_check(false); }
CLI::Validator non_negative_number() { return number_check(true); }

void add_global_flags(CLI::App& app, GlobalOptions& global) {
  app.add_option("--threads", global.threads, "Worker threads (0: all cores)")
      ->check(non_negative_number());
  app.add_flag("-q,--quiet", global.quiet, "No progress and no summary on the terminal");
  app.add_flag("--strict", global.strict,
               "Treat every warning as an error: exit 1 and write no output");
}

void Warnings::warn(const std::string& text) {
  if (global_->strict) throw InvalidInputError("--strict: " + text);
  list_.push_back(text);
  std::fprintf(stderr, "cager: warning: %s\n", text.c_str());
  std::fflush(stderr);
}

nlohmann::json Warnings::json() const { return nlohmann::json(list_); }

void apply_threads(const GlobalOptions& global) {
  if (global.threads > 0) omp_set_num_threads(global.threads);
  // Eigen's own GEMM threading sizes its cache blocks by the thread count, so
  // the same product sums in another order with 1 and with 2 threads (the
  // inverse map of a fit, the QR and SVD behind it): outputs would differ in
  // their last bits. The library's parallel loops split the work into fixed
  // blocks instead; Eigen runs each block on one thread.
  Eigen::setNbThreads(1);
}

namespace {


/// What is on stderr's progress line: shared by the library's progress
/// callbacks and a RunClock's ticker, under one mutex.
struct ProgressLine {
  bool quiet = false;
  bool tty = false;
  std::mutex mutex;
  std::string stage;                 // the library stage reporting fractions
  Clock::time_point stage_start{};
  Clock::time_point last_report{};   // when the library last reported
  int last_percent = -1;
  int last_quarter = -1;
  bool drawn = false;                // a partial line is on the terminal

  void draw(const std::string& text, bool done) {
    std::fprintf(stderr, "\r  %-60s%s", text.c_str(), done ? "\n" : "");
    drawn = !done;
    std::fflush(stderr);
  }
  void finish_line() {
    if (drawn) std::fputc('\n', stderr);
    drawn = false;
  }

  bool report(std::string_view name, double fraction) {
    std::lock_guard lock(mutex);
    if (quiet) return true;
    const auto now = Clock::now();
    if (name != stage) {
      if (tty) finish_line();
      stage = std::string(name);
      stage_start = now;
      last_percent = -1;
      last_quarter = -1;
    }
    last_report = now;
    const double f = std::clamp(fraction, 0.0, 1.0);
    const int percent = static_cast<int>(f * 100.0);
    const double elapsed = seconds_since(stage_start);
    if (tty) {
      if (percent == last_percent) return true;
      last_percent = percent;
      constexpr int width = 24;
      const int filled = static_cast<int>(f * width);
      draw(fmt::format("{:<28} [{}{}] {:3d}% {:6.1f} s", stage, std::string(filled, '#'),
                       std::string(width - filled, '.'), percent, elapsed),
           percent >= 100);
    } else {
      const int quarter = static_cast<int>(f * 4.0);
      if (quarter == last_quarter) return true;
      last_quarter = quarter;
      if (percent >= 100)
        std::fprintf(stderr, "  %s done in %.1f s\n", stage.c_str(), elapsed);
      else if (elapsed > 1.0)
        std::fprintf(stderr, "  %s %d%% (%.1f s)\n", stage.c_str(), percent, elapsed);
      std::fflush(stderr);
    }
    return true;
  }
};

}  // namespace

ProgressCallback make_progress(const GlobalOptions& global) {
  if (global.quiet) return {};
  auto line = std::make_shared<ProgressLine>();
  line->tty = ::isatty(STDERR_FILENO) != 0;
  return [line](std::string_view stage, double fraction) { return line->report(stage, fraction); };
}

struct RunClock::State {
  ProgressLine line;
  Clock::time_point start = Clock::now();
  std::vector<std::pair<std::string, double>> stages;  // name, ms (in first-run order)
  std::string current;                                 // the running stage ("" between stages)
  Clock::time_point current_start{};
  bool stop = false;
  std::condition_variable wake;

  double& slot(const std::string& name) {
    for (auto& [n, ms] : stages)
      if (n == name) return ms;
    stages.emplace_back(name, 0.0);
    return stages.back().second;
  }
};

RunClock::RunClock(const GlobalOptions& global) : state_(std::make_shared<State>()) {
  state_->line.quiet = global.quiet;
  state_->line.tty = ::isatty(STDERR_FILENO) != 0;
  if (global.quiet) return;
  // A stage with no progress of its own shows its elapsed time: a ticking line
  // on a terminal; otherwise a line after its first second, then every ten.
  ticker_ = std::thread([s = state_] {
    std::unique_lock lock(s->line.mutex);
    double next_line = 1.0;
    std::string last_stage;
    while (!s->stop) {
      s->wake.wait_for(lock, std::chrono::milliseconds(250));
      if (s->stop || s->current.empty()) continue;
      if (s->current != last_stage) {
        last_stage = s->current;
        next_line = 1.0;
      }
      const double elapsed = seconds_since(s->current_start);
      const bool library_busy = s->line.last_report > s->current_start &&
                                seconds_since(s->line.last_report) < 1.0;
      if (elapsed <= 1.0 || library_busy) continue;
      if (s->line.tty) {
        s->line.draw(fmt::format("{:<28} {:6.1f} s", s->current, elapsed), false);
      } else if (elapsed >= next_line) {
        std::fprintf(stderr, "  %s running (%.0f s)\n", s->current.c_str(), elapsed);
        std::fflush(stderr);
        next_line = next_line < 10.0 ? 10.0 : next_line + 10.0;
      }
    }
  });
}

RunClock::~RunClock() {
  {
    std::lock_guard lock(state_->line.mutex);
    state_->stop = true;
    if (state_->line.tty) state_->line.finish_line();
  }
  state_->wake.notify_all();
  if (ticker_.joinable()) ticker_.join();
}

ProgressCallback RunClock::progress() {
  if (state_->line.quiet) return {};
  return [s = state_](std::string_view stage, double fraction) {
    return s->line.report(stage, fraction);
  };
}

void RunClock::begin(const std::string& name) {
  std::lock_guard lock(state_->line.mutex);
  state_->current = name;
  state_->current_start = Clock::now();
  state_->slot(name);
}

void RunClock::end() {
  std::lock_guard lock(state_->line.mutex);
  const double seconds = seconds_since(state_->current_start);
  state_->slot(state_->current) += 1000.0 * seconds;
  if (!state_->line.quiet && seconds > 1.0) {
    if (state_->line.tty) {
      state_->line.draw(fmt::format("{:<28} {:6.1f} s", state_->current, seconds), true);
    } else {
      std::fprintf(stderr, "  %s took %.1f s\n", state_->current.c_str(), seconds);
      std::fflush(stderr);
    }
  }
  state_->current.clear();
}

double RunClock::ms(const std::string& name) const {
  std::lock_guard lock(state_->line.mutex);
  for (const auto& [n, ms] : state_->stages)
    if (n == name) return ms;
  return 0.0;
}

double RunClock::total_ms() const { return 1000.0 * seconds_since(state_->start); }

nlohmann::json RunClock::json() const {
  std::lock_guard lock(state_->line.mutex);
  nlohmann::json j = nlohmann::json::object();
  double sum = 0;
  for (const auto& [n, ms] : state_->stages) {
    j[n] = ms;
    sum += ms;
  }
  const double total = 1000.0 * seconds_since(state_->start);
  j["other"] = std::max(0.0, total - sum);
  j["total"] = total;
  return j;
}

std::string RunClock::line() const {
  const nlohmann::json j = json();
  std::string out;
  std::lock_guard lock(state_->line.mutex);
  for (const auto& [n, ms] : state_->stages) out += fmt::format("{} {:.0f} ms, ", n, ms);
  return out + fmt::format("other {:.0f} ms, total {:.0f} ms", j["other"].get<double>(),
                           j["total"].get<double>());
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is KiB on Linux
}

void say(const GlobalOptions& global, const std::string& text) {
  if (!global.quiet) std::fputs(text.c_str(), stdout);
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidInputError(path + ": not JSON (" + e.what() + ")");
  }
}

void write_json(const std::string& path, const nlohmann::json& j) {
  write_file_atomic(path, j.dump(2) + "\n");
}

void write_text(const std::string& path, const std::string& text) {
  write_file_atomic(path, text);
}

std::string stage_sequence_output(OutputSet& outputs, const std::string& path) {
  const bool folder = check_sequence_output_path(path);
  const std::string staged = outputs.stage(path, folder);
  return folder ? staged + "/" : staged;
}

std::string stage_obj_output(OutputSet& outputs, const std::string& path, const std::string& option) {
  const std::size_t dot = path.find_last_of('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".obj") throw InvalidInputError(option + " " + path + ": the mesh is written as OBJ: the name must end in .obj");
  return outputs.stage(path);
}

void warn_unremovable(const OutputSet& outputs, Warnings& warnings) {
  for (const std::string& line : outputs.unremovable())
    warnings.warn("stale temporary file of a dead run not removed: " + line);
}

void make_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError(dir + ": cannot create directory: " + ec.message());
}

}  // namespace cager::cli
