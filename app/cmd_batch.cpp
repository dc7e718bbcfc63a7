// `cager batch`: one `cager encode` per capture of a folder. A studio's
// library is a set of independent jobs, so each capture is its own process
// (this very executable, run again), at most --jobs at a time on this machine;
// spreading the captures over machines is a job scheduler's work (one
// `cager encode` per task, or one `cager batch --datasets ...` per machine).

#include "commands.hpp"
#include "report.hpp"
#include "study.hpp"

#include <cager/errors.hpp>
#include <cager/timer.hpp>

#include <fcntl.h>
#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <thread>

namespace cager::cli {

namespace fs = std::filesystem;

namespace {

struct BatchCommandOptions {
  std::string data;
  std::string datasets_list;  ///< comma separated; empty: every capture folder of `data`
  std::string out = "batch-results";
  int jobs = 1;
  bool skip_done = false;
  std::string mesh = "reference.obj";
  std::string cage = "cage.obj";  ///< a capture without it is encoded with --cage auto
  std::vector<std::string> encode_args;  ///< after `--`: passed to every encode
};

/// The frames of a capture: the first of these that exists.
constexpr std::array<const char*, 5> kFrameNames = {"animation.pc2", "animation.mdd", "animation.glb",
                                                    "animation.gltf", "frames"};

std::string frames_of(const fs::path& dir) {
  for (const char* name : kFrameNames)
    if (fs::exists(dir / name)) return (dir / name).string();
  return {};
}

/// The captures to run: those named, or every folder of `data` holding the
/// mesh and frames, sorted by name.
std::vector<std::string> capture_names(const BatchCommandOptions& o) {
  if (!fs::is_directory(o.data)) throw IoError(o.data + ": not a directory");
  std::vector<std::string> names;
  for (std::size_t at = 0; at < o.datasets_list.size();) {
    const std::size_t comma = std::min(o.datasets_list.find(',', at), o.datasets_list.size());
    if (comma > at) names.push_back(o.datasets_list.substr(at, comma - at));
    at = comma + 1;
  }
  if (names.empty()) {
    for (const auto& e : fs::directory_iterator(o.data))
      if (e.is_directory() && fs::exists(e.path() / o.mesh) && !frames_of(e.path()).empty())
        names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
  }
  for (const std::string& n : names) {
    const fs::path dir = fs::path(o.data) / n;
    if (!fs::exists(dir / o.mesh)) throw InvalidInputError(fmt::format("batch: {} has no {}", dir.string(), o.mesh));
    if (frames_of(dir).empty())
      throw InvalidInputError(fmt::format("batch: {} has no frames (animation.pc2, .mdd, .glb, .gltf or a frames/ folder)",
                                          dir.string()));
  }
  if (names.empty()) throw InvalidInputError("batch: " + o.data + " holds no capture folder (each needs " + o.mesh + " and its frames)");
  return names;
}

/// The command line of one capture's encode.
std::vector<std::string> encode_command(const BatchCommandOptions& o, const std::string& name, int threads) {
  const fs::path dir = fs::path(o.data) / name;
  std::vector<std::string> args = {"cager", "encode", "--mesh", (dir / o.mesh).string(), "--frames", frames_of(dir),
                                   "--cage", fs::exists(dir / o.cage) ? (dir / o.cage).string() : "auto",
                                   "-o", (fs::path(o.out) / name).string(), "--threads", std::to_string(threads),
                                   "--quiet"};
  // {name} and {out} in the extra options: the capture's name and output
  // folder (e.g. --pack {out}/{name}.cager, one file per capture).
  const std::string out = (fs::path(o.out) / name).string();
  for (std::string a : o.encode_args) {
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"{name}", name}, {"{out}", out}})
      for (std::size_t at = a.find(key); at != std::string::npos; at = a.find(key, at + value.size()))
        a.replace(at, key.size(), value);
    args.push_back(std::move(a));
  }
  return args;
}

/// Starts `args` on this executable with stdout and stderr to `log`.
pid_t start_job(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid < 0) throw IoError("batch: fork failed");
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    ::execv("/proc/self/exe", argv.data());
    std::_Exit(127);
  }
  return pid;
}

struct Job {
  std::string name;
  Clock::time_point start;
};

struct JobOutcome {
  std::string name;
  bool ok = false;
  bool skipped = false;
  double seconds = 0;
};

/// Runs the encodes, at most o.jobs at a time; one outcome per capture, in order.
std::vector<JobOutcome> run_jobs(const BatchCommandOptions& o, const std::vector<std::string>& names,
                                 const GlobalOptions& global) {
  const int jobs = std::max(1, o.jobs);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads = global.threads > 0 ? global.threads : std::max(1, cores / jobs);
  std::vector<JobOutcome> outcomes(names.size());
  std::map<pid_t, std::size_t> running;
  std::vector<Clock::time_point> starts(names.size());
  std::size_t next = 0, done = 0;
  auto finish_one = [&] {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    const auto it = running.find(pid);
    if (it == running.end()) return;
    JobOutcome& r = outcomes[it->second];
    r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    r.seconds = seconds_since(starts[it->second]);
    running.erase(it);
    ++done;
    say(global, fmt::format("batch: [{}/{}] {} {} in {:.1f} s\n", done, names.size(), r.name,
                            r.ok ? "done" : "FAILED (see " + (fs::path(o.out) / (r.name + ".log")).string() + ")",
                            r.seconds));
  };
  while (next < names.size() || !running.empty()) {
    if (next < names.size() && static_cast<int>(running.size()) < jobs) {
      const std::size_t i = next++;
      JobOutcome& r = outcomes[i];
      r.name = names[i];
      const fs::path dir = fs::path(o.out) / r.name;
      if (o.skip_done && fs::exists(dir / "report.json")) {
        r.ok = r.skipped = true;
        ++done;
        say(global, fmt::format("batch: [{}/{}] {} already done, skipped\n", done, names.size(), r.name));
        continue;
      }
      make_directory(o.out);
      const std::string log = (fs::path(o.out) / (r.name + ".log")).string();
      starts[i] = Clock::now();
      running.emplace(start_job(encode_command(o, r.name, threads), log), i);
      continue;
    }
    finish_one();
  }
  return outcomes;
}

void run_batch(const BatchCommandOptions& o, const GlobalOptions& global) {
  const std::vector<std::string> names = capture_names(o);
  say(global, fmt::format("batch: {} captures, {} at a time\n", names.size(), std::max(1, o.jobs)));
  const std::vector<JobOutcome> outcomes = run_jobs(o, names, global);
  nlohmann::json all = nlohmann::json::array();
  std::string md = encode_table_header();
  std::vector<std::string> failed;
  for (const JobOutcome& r : outcomes) {
    const fs::path dir = fs::path(o.out) / r.name;
    if (!r.ok) {
      failed.push_back(r.name);
      md += fmt::format("| {} | failed: see {}.log |\n", r.name, (fs::path(o.out) / r.name).string());
      all.push_back({{"dataset", r.name}, {"failed", true}, {"seconds", r.seconds}});
      continue;
    }
    nlohmann::json rep = read_json((dir / "report.json").string());
    const std::string config = rep.value("solver", std::string("-")) + ":" +
                               (rep.contains("regularization") ? rep["regularization"].value("kind", std::string("-")) : "-");
    md += encode_table_row(r.name, config, rep);
    rep.erase("per_frame");
    rep.erase("singular_values");
    rep["dataset"] = r.name;
    rep["skipped"] = r.skipped;
    rep["seconds"] = r.seconds;
    all.push_back(std::move(rep));
  }
  write_study(o.out, "batch", all, md, global);
  if (!failed.empty()) {
    std::string list;
    for (const std::string& n : failed) list += (list.empty() ? "" : ", ") + n;
    throw InvalidInputError(fmt::format("batch: {} of {} encodes failed: {} (their logs are in {})", failed.size(),
                                        outcomes.size(), list, o.out));
  }
}

}  // namespace

void add_batch_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<BatchCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "batch",
      "Encode every capture of a folder, one `cager encode` process per capture (up to --jobs at once); "
      "arguments after -- go to every encode");
  cmd->add_option("data", o->data, "Folder of captures: one subfolder each, with reference.obj, its frames "
                                   "(animation.pc2, .mdd, .glb, .gltf or a frames/ folder of OBJ) and cage.obj "
                                   "(without it: --cage auto)")
      ->required();
  // One value, comma separated, so that a `--` after it still starts the encode options.
  cmd->add_option("--datasets", o->datasets_list, "Only these captures (subfolder names, comma separated)");
  cmd->add_option("-o,--out", o->out, "Output folder: one encode folder and log per capture, batch.json, batch.md")
      ->capture_default_str();
  cmd->add_option("-j,--jobs", o->jobs, "Encodes run at once (each gets cores / jobs threads unless --threads)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--skip-done", o->skip_done, "Skip captures whose output folder already has a report.json (resume)");
  cmd->add_option("--mesh-name", o->mesh, "File name of each capture's mesh")->capture_default_str();
  cmd->add_option("--cage-name", o->cage, "File name of each capture's cage")->capture_default_str();
  cmd->add_option("encode_args", o->encode_args, "After --: options for every `cager encode`; {name} and {out} in them stand for the capture's name and output folder");
  add_study_callback(*cmd, global, o, run_batch);
}

}  // namespace cager::cli
