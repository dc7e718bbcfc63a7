#pragma once
// The sample block that PC2 and MDD share: float32 x, y, z of every point of
// every frame, frame-major; only the byte order differs (never installed).

#include <cager/errors.hpp>
#include <cager/types.hpp>

#include "internal/atomic_file.hpp"
#include "internal/parallel.hpp"
#include "io/file_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cager::internal {

/// Reads `count` frames of `n` xyz float32 triples stored from byte `offset`
/// of `file` through a buffer of a few megabytes rather than one the size of
/// the file (touching fresh pages costs more than the decoding, and the
/// buffer stays in cache), and hands the bytes of frame k of the chunk to
/// decode(k, bytes), frames in parallel; decode returns the first point with
/// a non-finite value, or n. Such a value is a FormatError naming the file,
/// the frame (numbered from `first_frame`) and the point; the first one in
/// file order is reported whatever the thread count.
template <typename Decode>
void decode_xyz_frames(const InputFile& file, std::uint64_t offset, Index n, Index count, Index first_frame,
                       Decode&& decode) {
  const std::size_t frame_bytes = static_cast<std::size_t>(n) * 12;
  constexpr std::size_t kChunkBytes = std::size_t{4} << 20;
  const Index chunk = std::max<Index>(1, static_cast<Index>(kChunkBytes / frame_bytes));
  std::unique_ptr<unsigned char[]> buffer(
      new unsigned char[frame_bytes * static_cast<std::size_t>(std::min(chunk, count))]);
  std::vector<Index> bad(static_cast<std::size_t>(std::min(chunk, count)));
  for (Index begin = 0; begin < count; begin += chunk) {
    const Index frames = std::min(chunk, count - begin);
    file.read_at(offset + frame_bytes * static_cast<std::uint64_t>(begin), buffer.get(),
                 frame_bytes * static_cast<std::size_t>(frames));
    parallel_for(frames, [&](std::ptrdiff_t k) {
      bad[static_cast<std::size_t>(k)] = decode(begin + k, buffer.get() + frame_bytes * static_cast<std::size_t>(k));
    });
    for (Index k = 0; k < frames; ++k)
      if (const Index j = bad[static_cast<std::size_t>(k)]; j < n)
        throw FormatError(file.path(), "non-finite value at frame " +
                                           std::to_string(first_frame + begin + k) + ", point " +
                                           std::to_string(j));
  }
}

/// The first of the n points at `p` with a non-finite coordinate, or n.
inline Index first_non_finite_point(const unsigned char* p, Index n, bool big) {
  for (Index j = 0; j < n; ++j, p += 12)
    if (!(std::isfinite(load<float>(p, big)) && std::isfinite(load<float>(p + 4, big)) &&
          std::isfinite(load<float>(p + 8, big))))
      return j;
  return n;
}

/// `count` frames (decode_xyz_frames) into an n by 3 count matrix.
/// Into X, resized only when its shape differs: a stream reading chunk after
/// chunk into the same matrix then maps fresh pages once, not per chunk (a
/// chunk of 64 frames of 100k points, 150 MB, read into a new matrix each
/// time runs at a tenth of the speed).
inline void read_xyz_frames(const InputFile& file, std::uint64_t offset, Index n, Index count, bool big,
                            Index first_frame, Eigen::MatrixXd& X) {
  if (X.rows() != n || X.cols() != 3 * count) X.resize(n, 3 * count);
  // A valid file may announce 2^31 frames of no point (or the converse):
  // nothing to read, and nothing may be allocated per frame.
  if (X.size() == 0) return;
  decode_xyz_frames(file, offset, n, count, first_frame, [&](Index t, const unsigned char* p) {
    const unsigned char* frame = p;
    double* x = X.col(3 * t).data();
    double* y = X.col(3 * t + 1).data();
    double* z = X.col(3 * t + 2).data();
    bool finite = true;
    for (Index j = 0; j < n; ++j, p += 12) {
      const float fx = load<float>(p, big);
      const float fy = load<float>(p + 4, big);
      const float fz = load<float>(p + 8, big);
      x[j] = fx;
      y[j] = fy;
      z[j] = fz;
      // branch-free: a NaN or an infinity makes the sum non-finite (a sum that
      // overflows only costs the exact search below, which then finds nothing)
      finite &= std::isfinite(fx + fy + fz);
    }
    return finite ? n : first_non_finite_point(frame, n, big);
  });
}

/// Rows `rows` (each in [0, n)) of `count` frames into a rows.size() by
/// 3 count matrix: the values of read_xyz_frames at those rows, bit for bit.
/// Every value of the frames is still checked (the same FormatError for the
/// same first non-finite value), on the float32 bits in the buffer: only the
/// rows asked for are converted and stored, which is where the time of a
/// full read goes when a few hundred rows of 100,000 are wanted.
inline void read_xyz_rows(const InputFile& file, std::uint64_t offset, Index n, Index count, bool big,
                          Index first_frame, const Eigen::Ref<const Eigen::VectorXi>& rows, Eigen::MatrixXd& X) {
  const Index k = rows.size();
  if (X.rows() != k || X.cols() != 3 * count) X.resize(k, 3 * count);
  if (n == 0 || count == 0) return;
  // A float32 is an infinity or a NaN exactly when its 8 exponent bits are
  // all set: the low 7 bits of its most significant byte and the top bit of
  // the next (bytes 3 and 2 of a little-endian float, 0 and 1 of a big one).
  const std::size_t high = big ? 0 : 3, low = big ? 1 : 2;
  decode_xyz_frames(file, offset, n, count, first_frame, [&](Index t, const unsigned char* p) {
    unsigned all_set = 0;
    for (std::size_t w = 0; w < 12 * static_cast<std::size_t>(n); w += 4)
      all_set |= static_cast<unsigned>((p[w + high] & 0x7f) == 0x7f) & (p[w + low] >> 7);
    for (Index i = 0; i < k; ++i) {
      const unsigned char* q = p + 12 * static_cast<std::size_t>(rows(i));
      for (Index c = 0; c < 3; ++c) X(i, 3 * t + c) = load<float>(q + 4 * c, big);
    }
    return all_set ? first_non_finite_point(p, n, big) : n;
  });
}

inline Eigen::MatrixXd read_xyz_frames(const InputFile& file, std::uint64_t offset, Index n,
                                       Index count, bool big, Index first_frame) {
  Eigen::MatrixXd X;
  read_xyz_frames(file, offset, n, count, big, first_frame, X);
  return X;
}

/// Encodes frame t of X (n by 3T) as n xyz float32 triples at `dst`.
inline void encode_xyz_frame(const Eigen::Ref<const Eigen::MatrixXd>& X, Index t, bool big,
                             unsigned char* dst) {
  for (Index j = 0; j < X.rows(); ++j)
    for (Index c = 0; c < 3; ++c, dst += 4) store<float>(dst, static_cast<float>(X(j, 3 * t + c)), big);
}

/// Writes `header` then every frame of X as xyz float32 triples into `path`,
/// through an atomic output file: a failed write leaves the old file.
inline void write_point_cache(const std::string& path, const std::string& header,
                              const Eigen::Ref<const Eigen::MatrixXd>& X, bool big) {
  AtomicOutputFile file(path);
  file.stream().write(header.data(), static_cast<std::streamsize>(header.size()));
  std::vector<unsigned char> frame(static_cast<std::size_t>(X.rows()) * 12);
  for (Index t = 0; t < X.cols() / 3; ++t) {
    encode_xyz_frame(X, t, big, frame.data());
    file.stream().write(reinterpret_cast<const char*>(frame.data()), static_cast<std::streamsize>(frame.size()));
  }
  file.commit();
}

/// Throws InvalidInputError (prefixed by `path`) unless X is n by 3T with
/// finite values that float32 can hold and counts that fit 32 bits.
inline void check_point_cache_input(const std::string& path,
                                    const Eigen::Ref<const Eigen::MatrixXd>& X) {
  if (X.cols() % 3 != 0)
    throw InvalidInputError(path + ": X must be n by 3T, got " + std::to_string(X.cols()) +
                            " columns");
  constexpr Index kMax = 2147483647;
  if (X.rows() > kMax || X.cols() / 3 > kMax)
    throw InvalidInputError(path + ": too many points or frames for 32-bit counts");
  // Beyond float range a value would be stored as an infinity, which the
  // readers (rightly) reject: refuse it here too.
  constexpr double kFloatMax = 3.4028234663852886e38;
  if (!X.allFinite() || (X.size() > 0 && X.cwiseAbs().maxCoeff() > kFloatMax))
    throw InvalidInputError(path + ": X has NaN, infinite or beyond-float32 values");
}

}  // namespace cager::internal
