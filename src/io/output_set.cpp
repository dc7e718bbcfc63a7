#include <cager/io/output_set.hpp>

#include <cager/errors.hpp>

#include "internal/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace cager {

namespace fs = std::filesystem;

namespace {

/// The parent folder of `target` ("." for a bare name); a trailing '/' is ignored.
fs::path parent_of(const fs::path& target) {
  const fs::path p = target.parent_path();
  return p.empty() ? fs::path(".") : p;
}

/// `target` without trailing slashes (a folder given as "frames/").
std::string strip_slashes(std::string s) {
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

bool process_is_dead(long pid) {
  return pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

bool is_staging_name(const std::string& name) { return name.rfind(".cager", 0) == 0; }

}  // namespace

long temporary_owner(const std::string& name) {
  const std::size_t at = name.rfind(".tmp.");
  if (at == std::string::npos || at == 0) return -1;
  const std::string digits = name.substr(at + 5);
  if (digits.empty() || digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stol(digits);
}

std::vector<std::string> remove_stale_temporaries(const std::string& dir) {
  std::vector<std::string> failed;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return failed;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const long pid = temporary_owner(name);
    if (pid < 0 || pid == static_cast<long>(::getpid()) || !process_is_dead(pid)) continue;
    std::error_code rm;
    const bool folder = it->is_directory(rm);
    if (folder && !is_staging_name(name)) continue;  // only our staging folders
    if (folder) fs::remove_all(it->path(), rm);
    else fs::remove(it->path(), rm);
    if (rm) failed.push_back(it->path().string() + ": " + rm.message());
  }
  return failed;
}

void write_file_atomic(const std::string& path, const std::string& bytes) {
  internal::write_file_atomic(path, bytes);
}

OutputSet::~OutputSet() {
  if (!committed_) remove_staging();
}

void OutputSet::remove_staging() {
  for (const auto& [parent, staging] : staging_) {
    std::error_code ec;
    fs::remove_all(staging, ec);
  }
  // The folders stage() created, deepest first, if nothing else went into them
  // (after a commit, those that hold a target stay).
  for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
    std::error_code ec;
    fs::remove(*it, ec);  // fails, harmlessly, on a folder that is not empty
  }
}

std::string OutputSet::staging_folder(const std::string& parent, const std::string& target) {
  for (const auto& [p, s] : staging_)
    if (p == parent) return s;
  std::error_code ec;
  // The folders about to be created, outermost first, so that a failed run
  // takes them away again.
  std::vector<std::string> missing;
  for (fs::path p = fs::absolute(parent, ec); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.insert(missing.begin(), p.string());
    if (p == p.parent_path()) break;
  }
  fs::create_directories(parent, ec);
  if (ec) throw IoError(target + ": cannot create its folder " + parent + ": " + ec.message());
  created_.insert(created_.end(), missing.begin(), missing.end());
  for (const std::string& line : remove_stale_temporaries(parent)) unremovable_.push_back(line);
  const std::string pid = std::to_string(::getpid());
  for (int k = 0; k < 1000; ++k) {
    const std::string name = (k == 0 ? std::string(".cager") : ".cager-" + std::to_string(k)) + ".tmp." + pid;
    const std::string staging = (fs::path(parent) / name).string();
    if (::mkdir(staging.c_str(), 0777) == 0) {
      staging_.emplace_back(parent, staging);
      return staging;
    }
    if (errno != EEXIST)
      throw IoError(target + ": cannot write in its folder " + parent + ": " + std::strerror(errno));
  }
  throw IoError(target + ": cannot create a staging folder in " + parent);
}

std::string OutputSet::stage(const std::string& target_in, bool folder) {
  const std::string target = strip_slashes(target_in);
  if (target.empty()) throw InvalidInputError("empty output path");
  for (const Entry& e : entries_)
    if (fs::path(e.target).lexically_normal() == fs::path(target).lexically_normal())
      throw InvalidInputError(target + ": named twice as an output");
  std::error_code ec;
  const auto status = fs::status(target, ec);
  if (fs::exists(status)) {
    if (folder && !fs::is_directory(status))
      throw InvalidInputError(target + ": exists and is not a folder (a folder of OBJ frames is to go there)");
    if (!folder && fs::is_directory(status))
      throw InvalidInputError(target + ": is a folder (a file is to go there)");
    if (folder)
      for (const std::string& line : remove_stale_temporaries(target)) unremovable_.push_back(line);
  }
  const std::string parent = parent_of(target).string();
  const std::string staging = staging_folder(parent, target);
  Entry e{target, (fs::path(staging) / fs::path(target).filename()).string(), folder};
  entries_.push_back(std::move(e));
  return entries_.back().staged;
}

const std::string& OutputSet::staged(const std::string& target_in) const {
  const std::string target = strip_slashes(target_in);
  for (const Entry& e : entries_)
    if (e.target == target) return e.staged;
  throw InvalidInputError(target + ": not an output of this run");
}

void OutputSet::remove_on_commit(const std::string& target) { removals_.push_back(target); }

void OutputSet::commit() {
  for (const Entry& e : entries_) {
    std::error_code ec;
    if (!fs::exists(e.staged, ec)) throw IoError(e.target + ": was not written");
    if (e.folder && fs::is_directory(e.target, ec)) {
      // Swap the new folder in, then remove the old one (now in the staging folder).
      if (::renameat2(AT_FDCWD, e.staged.c_str(), AT_FDCWD, e.target.c_str(), RENAME_EXCHANGE) != 0) {
        // No RENAME_EXCHANGE on this file system: move the old one aside first.
        const std::string old = e.staged + ".old";
        if (std::rename(e.target.c_str(), old.c_str()) != 0 ||
            std::rename(e.staged.c_str(), e.target.c_str()) != 0)
          throw IoError(e.target + ": cannot replace the folder: " + std::strerror(errno));
      }
      continue;
    }
    if (std::rename(e.staged.c_str(), e.target.c_str()) != 0)
      throw IoError(e.target + ": cannot move the new file into place: " + std::strerror(errno));
  }
  for (const std::string& r : removals_) {
    std::error_code ec;
    fs::remove(r, ec);
  }
  committed_ = true;
  remove_staging();
}

}  // namespace cager
