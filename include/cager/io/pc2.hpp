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

/// Reads and validates the header only: the magic, version 1, counts >= 0,
/// a finite start frame, a finite positive sample rate, and a file size of
/// exactly 32 + samples * points * 12 bytes (the message gives the expected
/// and the actual size). Throws IoError if the file cannot be read,
/// FormatError otherwise. Nothing is allocated from the counts.
Pc2Header read_pc2_header(const std::string& path);

/// PC2 counts time in scene frames and stores no frame rate; a sample rate
/// of 1 (a sample every frame) is read as this many frames per second, the
/// default of Sequence and of Blender's scenes.
inline constexpr double kPc2SceneFps = 24.0;

/// Reads all frames (header checks as `read_pc2_header`; a NaN or infinite
/// value is a FormatError naming the frame and the point). The sample rate
/// is the step between samples in scene frames, so `fps` of the result is
/// kPc2SceneFps / sample_rate (24 for the usual rate 1) and start_frame is
/// as stored; `write_sequence` writes them back the same way, so that a
/// sequence at 24 fps from any source becomes a PC2 with sample rate 1.
Sequence read_pc2(const std::string& path);

/// Streams `count` frames starting at `first` (n by 3 count), for pipelines
/// that do not hold the whole sequence: only those frames are read (the
/// header and the file size are still checked). InvalidInputError if the
/// range is not inside [0, samples).
Eigen::MatrixXd read_pc2_frames(const std::string& path, Index first, Index count);

/// Writes X (n by 3T) as PC2 (start frame and sample rate from the arguments).
/// Written to a temporary file then renamed. Values are rounded to float32;
/// NaN, Inf, values beyond float32 range and a sample rate <= 0 are
/// InvalidInputError.
void write_pc2(const std::string& path, MatrixCRef X, double start_frame = 0.0,
               double sample_rate = 1.0);

}  // namespace cager
