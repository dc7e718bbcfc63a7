#include "cli_common.hpp"

#include <cager/errors.hpp>

#include <Eigen/Core>
#include <fmt/core.h>
#include <omp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>

#include "../src/internal/atomic_file.hpp"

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
  if (global.threads > 0) {
    omp_set_num_threads(global.threads);
    Eigen::setNbThreads(global.threads);
  }
}

ProgressCallback make_progress(const GlobalOptions& global) {
  if (global.quiet) return {};
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  struct State {
    std::string stage;
    int last_percent = -1;
    std::mutex mutex;
  };
  auto state = std::make_shared<State>();
  return [state, tty](std::string_view stage, double fraction) {
    std::lock_guard lock(state->mutex);
    const int percent = static_cast<int>(fraction * 100.0);
    if (stage != state->stage) {
      state->stage = std::string(stage);
      state->last_percent = -1;
    }
    if (percent == state->last_percent) return true;
    state->last_percent = percent;
    if (tty) {
      std::fprintf(stderr, "\r  %-28s %3d%%%s", state->stage.c_str(), percent,
                   percent >= 100 ? "\n" : "");
    } else if (percent >= 100) {
      std::fprintf(stderr, "  %s done\n", state->stage.c_str());
    }
    std::fflush(stderr);
    return true;
  };
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is KiB on Linux
}

void say(const GlobalOptions& global, const std::string& text) {
  if (!global.quiet) std::fputs(text.c_str(), stdout);
}

void write_json(const std::string& path, const nlohmann::json& j) {
  internal::write_file_atomic(path, j.dump(2) + "\n");
}

void write_text(const std::string& path, const std::string& text) {
  internal::write_file_atomic(path, text);
}

std::string stage_sequence_output(internal::OutputSet& outputs, const std::string& path) {
  const bool folder = check_sequence_output_path(path);
  const std::string staged = outputs.stage(path, folder);
  return folder ? staged + "/" : staged;
}

std::string stage_obj_output(internal::OutputSet& outputs, const std::string& path, const std::string& option) {
  const std::size_t dot = path.find_last_of('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".obj") throw InvalidInputError(option + " " + path + ": the mesh is written as OBJ: the name must end in .obj");
  return outputs.stage(path);
}

void warn_unremovable(const internal::OutputSet& outputs, Warnings& warnings) {
  for (const std::string& line : outputs.unremovable())
    warnings.warn("stale temporary file of a dead run not removed: " + line);
}

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

void make_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError(dir + ": cannot create directory: " + ec.message());
}

}  // namespace cager::cli
