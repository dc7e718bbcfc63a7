// PC2 point caches. The header is validated completely, the file size
// included, before anything is allocated, so a corrupted count can never ask
// for a huge buffer: the sample matrix is at most twice the size of a file
// that really exists.

#include <cager/errors.hpp>
#include <cager/io/pc2.hpp>

#include "internal/atomic_file.hpp"
#include "io/file_util.hpp"
#include "io/point_cache.hpp"
#include "io/stream_internal.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace cager {
namespace {

constexpr std::size_t kHeaderBytes = 32;
constexpr char kMagic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};

Pc2Header parse_header(const internal::InputFile& file) {
  const std::string& path = file.path();
  if (file.size() < kHeaderBytes)
    throw FormatError(path, "truncated PC2 header: the file has " + std::to_string(file.size()) +
                                " bytes, the header alone needs 32");
  unsigned char h[kHeaderBytes];
  file.read_at(0, h, kHeaderBytes);
  if (std::memcmp(h, kMagic, sizeof kMagic) != 0)
    throw FormatError(path, "not a PC2 file (the first 12 bytes are not \"POINTCACHE2\\0\")");
  const auto version = internal::load<std::int32_t>(h + 12, false);
  if (version != 1)
    throw FormatError(path, "unsupported PC2 version " + std::to_string(version) + " (expected 1)");
  Pc2Header header;
  header.points = internal::load<std::int32_t>(h + 16, false);
  header.start_frame = internal::load<float>(h + 20, false);
  header.sample_rate = internal::load<float>(h + 24, false);
  header.samples = internal::load<std::int32_t>(h + 28, false);
  if (header.points < 0)
    throw FormatError(path, "negative point count " + std::to_string(header.points));
  if (header.samples < 0)
    throw FormatError(path, "negative sample count " + std::to_string(header.samples));
  if (!std::isfinite(header.start_frame))
    throw FormatError(path, "non-finite start frame in the PC2 header");
  if (!(std::isfinite(header.sample_rate) && header.sample_rate > 0.0f))
    throw FormatError(path, "PC2 sample rate must be finite and positive, got " +
                                std::to_string(header.sample_rate));
  std::uint64_t expected = 0;
  const bool fits = internal::checked_size(static_cast<std::uint64_t>(header.points) * 12u,
                                           static_cast<std::uint64_t>(header.samples), kHeaderBytes,
                                           expected);
  if (!fits || expected != file.size()) {
    const std::string want = fits ? std::to_string(expected) : std::string("more than 2^64");
    throw FormatError(path, std::string(!fits || expected > file.size() ? "truncated" : "oversized") +
                                " PC2 file: " + std::to_string(header.points) + " points and " +
                                std::to_string(header.samples) + " samples need " + want +
                                " bytes, the file has " + std::to_string(file.size()));
  }
  return header;
}

/// Frames [first, first + count) of a validated file, n by 3 count.
Eigen::MatrixXd read_frames(const internal::InputFile& file, const Pc2Header& header, Index first,
                            Index count) {
  const std::uint64_t frame_bytes = static_cast<std::uint64_t>(header.points) * 12;
  return internal::read_xyz_frames(file, kHeaderBytes + frame_bytes * static_cast<std::uint64_t>(first),
                                   header.points, count, false, first);
}

}  // namespace

Pc2Header internal::parse_pc2_header(const internal::InputFile& file) { return parse_header(file); }

Pc2Header read_pc2_header(const std::string& path) {
  const internal::InputFile file(path);
  return parse_header(file);
}

Sequence read_pc2(const std::string& path) {
  const internal::InputFile file(path);
  const Pc2Header header = parse_header(file);
  Sequence seq;
  seq.X = read_frames(file, header, 0, header.samples);
  seq.fps = kPc2SceneFps / static_cast<double>(header.sample_rate);
  seq.start_frame = header.start_frame;
  return seq;
}

Eigen::MatrixXd read_pc2_frames(const std::string& path, Index first, Index count) {
  const internal::InputFile file(path);
  const Pc2Header header = parse_header(file);
  if (first < 0 || count < 0 || first > header.samples - count)
    throw InvalidInputError(path + ": frames [" + std::to_string(first) + ", " +
                            std::to_string(first + count) + ") requested, the file has " +
                            std::to_string(header.samples));
  return read_frames(file, header, first, count);
}

void write_pc2(const std::string& path, MatrixCRef X, double start_frame, double sample_rate) {
  internal::check_point_cache_input(path, X);
  const Index n = X.rows();
  const Index frames = X.cols() / 3;
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  if (!(std::isfinite(start_frame) && std::abs(start_frame) <= kFloatMax))
    throw InvalidInputError(path + ": start frame must be finite");
  if (!(std::isfinite(sample_rate) && sample_rate > 0.0 && sample_rate <= kFloatMax &&
        static_cast<float>(sample_rate) > 0.0f))
    throw InvalidInputError(path + ": sample rate must be finite and positive");

  std::string header(kMagic, sizeof kMagic);
  internal::append<std::int32_t>(header, 1, false);
  internal::append<std::int32_t>(header, static_cast<std::int32_t>(n), false);
  internal::append<float>(header, static_cast<float>(start_frame), false);
  internal::append<float>(header, static_cast<float>(sample_rate), false);
  internal::append<std::int32_t>(header, static_cast<std::int32_t>(frames), false);
  internal::write_point_cache(path, header, X, false);
}

}  // namespace cager
