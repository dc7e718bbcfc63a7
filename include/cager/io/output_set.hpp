#pragma once
/// \file
/// Outputs that appear together or not at all, for programs built on the
/// library (the CLI writes every command's outputs this way).
///
/// An OutputSet is a set of output files written as one: every output is
/// first written into a staging folder beside its target, and only once all
/// of them are complete are they renamed into place. A run that fails (or is
/// killed) before then leaves every previous output untouched, and the
/// staging folder is removed (by the destructor, or by the next run writing
/// there when the process was killed). A single file is written atomically
/// by write_file_atomic. Errors are IoError naming the target, or
/// InvalidInputError for a target reserved twice or of the wrong kind.
/// POSIX only (rename, renameat2 where the file system has it, kill(pid, 0)
/// to tell a dead writer's temporaries); not thread-safe: one set per thread.

#include <string>
#include <utility>
#include <vector>

namespace cager {

/// Writes `bytes` to `path` atomically: into `path.tmp.PID`, then renamed
/// over `path`, so a crash or an error never leaves a half-written file
/// under the final name (IoError naming `path` on failure).
void write_file_atomic(const std::string& path, const std::string& bytes);

/// The temporaries of a process: `NAME.tmp.PID` (an atomic file write, see
/// AtomicOutputFile) and `.cager[-K].tmp.PID` (a staging folder of OutputSet).
/// Returns the pid when `name` has that form, else -1.
long temporary_owner(const std::string& name);

/// Removes the temporaries in `dir` (not recursive) whose process is dead
/// (kill(pid, 0) fails with ESRCH): files named `NAME.tmp.PID` and staging
/// folders `.cager[-K].tmp.PID`. Returns one line ("path: reason") for each
/// stale temporary it could not remove. A missing `dir` is no error.
std::vector<std::string> remove_stale_temporaries(const std::string& dir);

class OutputSet {
 public:
  OutputSet() = default;
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  /// Unless commit() succeeded: removes the staging folders and all they
  /// hold, and the folders stage() created for them when they are left empty.
  ~OutputSet();

  /// Reserves `target`, a file or (with `folder`) a whole folder that will
  /// replace any folder of that name, and returns the path to write it to.
  /// Creates the target's parent folder if needed and a staging folder in it
  /// now, so that an unwritable place is an IoError (naming the target)
  /// before any work is done; removes stale temporaries there (and in an
  /// existing target folder). InvalidInputError when the target is reserved
  /// twice or is a folder where a file is to go (or the converse).
  std::string stage(const std::string& target, bool folder = false);

  /// Where `target` (reserved by stage) is being written.
  const std::string& staged(const std::string& target) const;

  /// Deletes `target` at commit if it exists: a file a previous run wrote
  /// that this set replaces by nothing.
  void remove_on_commit(const std::string& target);

  /// Moves every staged output onto its target (a folder is swapped in with
  /// renameat2(RENAME_EXCHANGE) where the file system has it), deletes the
  /// remove_on_commit files, then removes the staging folders. IoError
  /// naming the target on failure.
  void commit();

  /// Stale temporaries found by stage() that could not be removed ("path: reason").
  const std::vector<std::string>& unremovable() const { return unremovable_; }

 private:
  struct Entry {
    std::string target, staged;
    bool folder = false;
  };
  std::string staging_folder(const std::string& parent, const std::string& target);
  /// Removes the staging folders, and the folders stage() created when they are left empty.
  void remove_staging();

  std::vector<Entry> entries_;
  std::vector<std::pair<std::string, std::string>> staging_;  ///< parent, staging folder
  std::vector<std::string> removals_;
  std::vector<std::string> created_;  ///< folders stage() created, outermost first
  std::vector<std::string> unremovable_;
  bool committed_ = false;
};

}  // namespace cager
