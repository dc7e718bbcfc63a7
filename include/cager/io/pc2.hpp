#pragma once
/// \file
/// PC2 point caches (Blender's Mesh Cache modifier, 3ds Max, Maya):
/// a 32-byte little-endian header (`char[12] "POINTCACHE2\0"`, `int32 version
/// = 1`, `int32 points`, `float32 start frame`, `float32 sample rate`,
/// `int32 samples`) followed by float32 x, y, z of every point of every frame,
/// frame-major. Values are float32 on disk and double in memory.

#include <cager/mesh.hpp>

#include <cstdint>
#include <string>

namespace cager {

struct Pc2Header {
  std::int32_t points = 0;
  float start_frame = 0.0f;
  float sample_rate = 1.0f;
  std::int32_t samples = 0;
};

/// Reads and validates the header only (size must be exactly
/// 32 + samples * points * 12 bytes). Throws FormatError otherwise.
Pc2Header read_pc2_header(const std::string& path);

/// Reads all frames. `fps` of the result is 1 / sample_rate when the sample
/// rate is a frame step (the PC2 convention), start_frame as stored.
Sequence read_pc2(const std::string& path);

/// Streams `count` frames starting at `first` (n by 3 count), for pipelines
/// that do not hold the whole sequence.
Eigen::MatrixXd read_pc2_frames(const std::string& path, Index first, Index count);

/// Writes X (n by 3T) as PC2 (start frame and sample rate from the arguments).
/// Written to a temporary file then renamed. NaN/Inf are rejected.
void write_pc2(const std::string& path, MatrixCRef X, double start_frame = 0.0,
               double sample_rate = 1.0);

}  // namespace cager
