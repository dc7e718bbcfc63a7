#pragma once
// Helpers shared by the readers and writers of src/io (never installed):
// a read-only file with positional reads, whole-file reads in one call, and
// fixed-endian loads and stores. The binary formats are defined byte by byte
// (PC2 and NPY little-endian, MDD big-endian), so values are assembled
// explicitly rather than read through a host-order struct.

#include <cager/errors.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

namespace cager::internal {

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

// std::byteswap is C++23; these cover the widths the formats use.
inline std::uint8_t byteswap(std::uint8_t v) { return v; }
inline std::uint16_t byteswap(std::uint16_t v) { return __builtin_bswap16(v); }
inline std::uint32_t byteswap(std::uint32_t v) { return __builtin_bswap32(v); }
inline std::uint64_t byteswap(std::uint64_t v) { return __builtin_bswap64(v); }

/// a * b + c in 64 bits; false on overflow. Sizes announced by a header are
/// computed with it, so that a corrupted count cannot wrap to a small size.
inline bool checked_size(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out) && !__builtin_add_overflow(out, c, &out);
}

/// Unsigned integer of `sizeof(T)` bytes, for byte-level reinterpretation.
template <typename T>
using UintOf = std::conditional_t<
    sizeof(T) == 1, std::uint8_t,
    std::conditional_t<sizeof(T) == 2, std::uint16_t,
                       std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;

/// Loads a T stored in little-endian (`big == false`) or big-endian order.
template <typename T>
T load(const void* src, bool big) {
  static_assert(std::is_trivially_copyable_v<T>);
  UintOf<T> u;
  std::memcpy(&u, src, sizeof(T));
  if constexpr (sizeof(T) > 1) {
    if (big != (std::endian::native == std::endian::big)) u = byteswap(u);
  }
  return std::bit_cast<T>(u);
}

/// Stores `value` in little-endian (`big == false`) or big-endian order.
template <typename T>
void store(void* dst, T value, bool big) {
  static_assert(std::is_trivially_copyable_v<T>);
  auto u = std::bit_cast<UintOf<T>>(value);
  if constexpr (sizeof(T) > 1) {
    if (big != (std::endian::native == std::endian::big)) u = byteswap(u);
  }
  std::memcpy(dst, &u, sizeof(T));
}

/// Appends `value` to `out` in the given byte order.
template <typename T>
void append(std::string& out, T value, bool big) {
  char bytes[sizeof(T)];
  store(bytes, value, big);
  out.append(bytes, sizeof(T));
}

}  // namespace cager::internal
