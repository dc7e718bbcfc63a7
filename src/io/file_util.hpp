#pragma once
// Helpers shared by the readers and writers of src/io (never installed):
// a read-only file with positional reads and whole-file reads in one call.
// The fixed-endian loads and stores (PC2 and NPY little-endian, MDD
// big-endian) and checked_size live with the codecs' byte helpers.

#include "codec/bytes.hpp"

#include <cager/errors.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>

namespace cager::internal {

/// The extension of the last path component, lower case ("" when none): how
/// read_sequence, the frame sources and the frame sinks choose a container.
inline std::string extension_of(const std::string& path) {
  const std::size_t dot = path.find_last_of('.');
  const std::size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

/// A regular file opened for reading; closes on destruction. Every failure is
/// an IoError naming the file. Only regular files: the size a reader checks
/// headers against, and the most it ever reads, is the one fstat reports, so
/// /dev/zero, a pipe or a directory is refused rather than read without end.
/// Positional reads (pread) let several threads share it.
class InputFile {
 public:
  explicit InputFile(const std::string& path) : path_(path) {
    // O_NONBLOCK: opening a FIFO would otherwise wait for a writer before
    // fstat could refuse it (it changes nothing for a regular file).
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd_ < 0) throw IoError(path + ": cannot open for reading: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd_, &st) != 0) {
      const int err = errno;
      ::close(fd_);
      throw IoError(path + ": cannot stat: " + std::strerror(err));
    }
    if (!S_ISREG(st.st_mode)) {
      ::close(fd_);
      throw IoError(path + ": not a regular file (a device, pipe or directory cannot be read as one)");
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  ~InputFile() { ::close(fd_); }

  const std::string& path() const { return path_; }
  std::uint64_t size() const { return size_; }

  /// Reads exactly `n` bytes at `offset` into `dst` (IoError on a short read).
  void read_at(std::uint64_t offset, void* dst, std::size_t n) const {
    auto* p = static_cast<char*>(dst);
    while (n > 0) {
      const ::ssize_t got = ::pread(fd_, p, n, static_cast<::off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) throw IoError(path_ + ": read failed: " + std::strerror(errno));
      if (got == 0) throw IoError(path_ + ": unexpected end of file (file changed while read?)");
      p += got;
      offset += static_cast<std::uint64_t>(got);
      n -= static_cast<std::size_t>(got);
    }
  }

  /// The whole file as bytes.
  std::string read_all() const {
    std::string bytes(static_cast<std::size_t>(size_), '\0');
    read_at(0, bytes.data(), bytes.size());
    return bytes;
  }

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

/// Reads a whole file in one call (IoError naming it on failure).
inline std::string read_whole_file(const std::string& path) { return InputFile(path).read_all(); }

}  // namespace cager::internal
