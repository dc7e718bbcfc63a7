// MDD point caches. Like PC2 (src/io/pc2.cpp), the counts and the exact file
// size are checked before anything is allocated; unlike PC2 the file is
// big-endian and stores a time per frame instead of a start and a step.

#include <cager/errors.hpp>
#include <cager/io/mdd.hpp>

#include "internal/atomic_file.hpp"
#include "io/file_util.hpp"
#include "io/point_cache.hpp"
#include "io/stream_internal.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace cager {
namespace {

constexpr bool kBig = true;

/// `x` rounded to the nearest integer when it is that close to it.
double snap(double x, double tolerance) {
  const double r = std::round(x);
  return std::abs(x - r) <= tolerance ? r : x;
}

/// Fills seq.fps and seq.start_frame from the frame times (see mdd.hpp).
void derive_timing(const std::vector<double>& times, Sequence& seq) {
  if (times.empty()) return;
  const double span = times.back() - times.front();
  const auto T = static_cast<double>(times.size());
  double largest = 0.0;
  for (double t : times) largest = std::max(largest, std::abs(t));
  // Each stored time is a float32 rounding (relative error 2^-24), so a
  // step can differ from the mean step by about 2 ulps of the largest time.
  const double slack = 4.0 * FLT_EPSILON * largest;
  if (times.size() >= 2 && span > 0.0) {
    const double step = span / (T - 1.0);
    bool regular = step > slack;
    for (std::size_t k = 1; regular && k < times.size(); ++k)
      regular = std::abs(times[k] - times[k - 1] - step) <= slack + 1e-6 * step;
    if (regular) {
      // The relative error of fps is about that of the step.
      const double fps = 1.0 / step;
      seq.fps = snap(fps, fps * (slack / span + 1e-6));
    }
  }
  seq.start_frame = snap(times.front() * seq.fps, seq.fps * slack + 1e-6);
}

}  // namespace

internal::MddHeader internal::parse_mdd_header(const internal::InputFile& file) {
  const std::string& path = file.path();
  if (file.size() < 8)
    throw FormatError(path, "truncated MDD header: the file has " + std::to_string(file.size()) +
                                " bytes, the header needs 8");
  unsigned char h[8];
  file.read_at(0, h, 8);
  const auto frames = internal::load<std::int32_t>(h, kBig);
  const auto points = internal::load<std::int32_t>(h + 4, kBig);
  if (frames < 0) throw FormatError(path, "negative frame count " + std::to_string(frames));
  if (points < 0) throw FormatError(path, "negative point count " + std::to_string(points));
  // 8 + T (4 + 12 n), each count below 2^31.
  std::uint64_t expected = 0;
  const bool fits = internal::checked_size(static_cast<std::uint64_t>(frames),
                                           4u + 12u * static_cast<std::uint64_t>(points), 8u,
                                           expected);
  if (!fits || expected != file.size()) {
    const std::string want = fits ? std::to_string(expected) : std::string("more than 2^64");
    throw FormatError(path, std::string(!fits || expected > file.size() ? "truncated" : "oversized") +
                                " MDD file: " + std::to_string(frames) + " frames of " +
                                std::to_string(points) + " points need " + want +
                                " bytes, the file has " + std::to_string(file.size()));
  }

  std::vector<unsigned char> time_bytes(4 * static_cast<std::size_t>(frames));
  if (!time_bytes.empty()) file.read_at(8, time_bytes.data(), time_bytes.size());
  MddHeader header;
  header.frames = frames;
  header.points = points;
  header.times.resize(static_cast<std::size_t>(frames));
  for (std::size_t t = 0; t < header.times.size(); ++t) {
    const float time = internal::load<float>(time_bytes.data() + 4 * t, kBig);
    if (!std::isfinite(time))
      throw FormatError(path, "non-finite time of frame " + std::to_string(t));
    header.times[t] = time;
  }
  return header;
}

void internal::derive_mdd_timing(const std::vector<double>& times, Sequence& seq) {
  derive_timing(times, seq);
}

MddContent read_mdd_with_times(const std::string& path) {
  const internal::InputFile file(path);
  internal::MddHeader header = internal::parse_mdd_header(file);
  MddContent content;
  content.times = std::move(header.times);
  content.sequence.X = internal::read_xyz_frames(file, 8 + 4 * static_cast<std::uint64_t>(header.frames),
                                                 header.points, header.frames, kBig, 0);
  derive_timing(content.times, content.sequence);
  return content;
}

Sequence read_mdd(const std::string& path) { return read_mdd_with_times(path).sequence; }

void write_mdd(const std::string& path, MatrixCRef X, double fps, double start_frame) {
  if (!(std::isfinite(fps) && fps > 0.0))
    throw InvalidInputError(path + ": fps must be finite and positive");
  if (!std::isfinite(start_frame)) throw InvalidInputError(path + ": start frame must be finite");
  std::vector<double> times(static_cast<std::size_t>(X.cols() / 3));
  for (std::size_t t = 0; t < times.size(); ++t)
    times[t] = (start_frame + static_cast<double>(t)) / fps;
  write_mdd_with_times(path, X, times);
}

void write_mdd_with_times(const std::string& path, MatrixCRef X, const std::vector<double>& times) {
  internal::check_point_cache_input(path, X);
  const Index n = X.rows();
  const Index frames = X.cols() / 3;
  if (static_cast<Index>(times.size()) != frames)
    throw InvalidInputError(path + ": " + std::to_string(times.size()) + " frame times for " +
                            std::to_string(frames) + " frames");
  for (double t : times)
    if (!(std::isfinite(t) && std::abs(t) <= std::numeric_limits<float>::max()))
      throw InvalidInputError(path + ": frame times must be finite float32 values");

  std::string head;
  internal::append<std::int32_t>(head, static_cast<std::int32_t>(frames), kBig);
  internal::append<std::int32_t>(head, static_cast<std::int32_t>(n), kBig);
  for (double t : times) internal::append<float>(head, static_cast<float>(t), kBig);
  internal::write_point_cache(path, head, X, kBig);
}

}  // namespace cager
