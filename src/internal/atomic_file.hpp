#pragma once
// Writes go to a temporary sibling file that is renamed over the target only
// once complete, so a crash or an error never leaves a half-written output
// under the final name.

#include <fstream>
#include <string>

namespace cager::internal {

class AtomicOutputFile {
 public:
  /// Opens `<path>.tmp.<pid>` for binary writing (IoError on failure).
  explicit AtomicOutputFile(std::string path);
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;
  /// Removes the temporary file unless commit() succeeded.
  ~AtomicOutputFile();

  std::ofstream& stream() { return out_; }
  /// The temporary file's path (to read back what was written, once flushed).
  const std::string& temporary_path() const { return tmp_; }
  /// Flushes, closes and renames onto the target (IoError on failure).
  void commit();

 private:
  std::string path_;
  std::string tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Writes `bytes` to `path` atomically.
void write_file_atomic(const std::string& path, const std::string& bytes);

/// Reads a whole file (IoError naming it on failure, or if it is not a regular
/// file: its size bounds the read). The same as io/file_util.hpp's read_whole_file.
std::string read_file(const std::string& path);

}  // namespace cager::internal
