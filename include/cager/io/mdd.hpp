#pragma once
/// \file
/// MDD point caches (LightWave, Blender's Mesh Cache modifier, 3ds Max):
/// big-endian throughout, `int32 frames`, `int32 points`, then `float32` time
/// in seconds of every frame, then `float32` x, y, z of every point of every
/// frame, frame-major. The size is exactly `8 + 4 T + 12 T n` bytes. Values
/// are float32 on disk and double in memory.

#include <cager/mesh.hpp>

#include <string>
#include <vector>

namespace cager {

/// An MDD file as stored: the sequence and the time of each frame.
struct MddContent {
  /// n by 3T positions; fps and start_frame as `read_mdd` derives them.
  Sequence sequence;
  /// T frame times in seconds (float32 values widened to double).
  std::vector<double> times;
};

/// Reads an MDD file and its frame times. When the times are evenly spaced
/// (T >= 2, a positive step, every step equal to within float32 rounding),
/// `fps` is 1 / step and `start_frame` is times[0] * fps (each snapped to the
/// nearest integer when within float32 rounding of it); otherwise fps keeps
/// its default and start_frame is times[0] * fps. Throws IoError if the file
/// cannot be read, FormatError on negative counts, a size other than
/// `8 + 4 T + 12 T n` (checked before allocating), or a non-finite time or value.
MddContent read_mdd_with_times(const std::string& path);

/// `read_mdd_with_times(path).sequence`.
Sequence read_mdd(const std::string& path);

/// Writes X (n by 3T) as MDD with frame t at time (start_frame + t) / fps
/// seconds. Written to a temporary file then renamed. Throws
/// InvalidInputError on NaN/Inf or beyond-float32 values, or fps <= 0.
void write_mdd(const std::string& path, MatrixCRef X, double fps = 24.0, double start_frame = 0.0);

/// Writes X (n by 3T) as MDD with the given T frame times in seconds (any
/// finite values, stored as float32).
void write_mdd_with_times(const std::string& path, MatrixCRef X, const std::vector<double>& times);

}  // namespace cager
