#pragma once
// What the frame sources and sinks (src/io/frame_*.cpp) share with the
// whole-file readers and writers (never installed): the point caches' header
// checks and the glTF baker, so that a stream reads the same values and
// raises the same errors as read_sequence.

#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/mesh.hpp>

#include "io/file_util.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cager::internal {

/// PC2: the header of an open file, checked as read_pc2_header checks it.
Pc2Header parse_pc2_header(const InputFile& file);
inline constexpr std::uint64_t kPc2HeaderBytes = 32;

/// MDD: counts and frame times, checked as read_mdd_with_times checks them
/// (size, negative counts, non-finite times); the samples start at byte
/// 8 + 4 frames.
struct MddHeader {
  Index frames = 0;
  Index points = 0;
  std::vector<double> times;
};
MddHeader parse_mdd_header(const InputFile& file);
/// fps and start_frame derived from the frame times (see read_mdd_with_times).
void derive_mdd_timing(const std::vector<double>& times, Sequence& seq);

/// A glTF animation parsed once and baked a range of frames at a time: the
/// frames equal those of read_gltf with the same options, bit for bit.
class GltfFrameBaker {
 public:
  virtual ~GltfFrameBaker() = default;
  virtual Index points() const = 0;
  virtual Index frames() const = 0;
  virtual double fps() const = 0;
  virtual double start_frame() const = 0;
  /// Frames [first, first + count) (a valid range) into out (n by 3 count).
  virtual void bake(Index first, Index count, Eigen::MatrixXd& out) const = 0;
};
/// Reads and parses `path`, checks the animation as read_gltf does (the same
/// errors, the same bounds on the bake), bakes nothing yet.
std::unique_ptr<GltfFrameBaker> open_gltf_baker(const std::string& path, double fps, int animation);

}  // namespace cager::internal
