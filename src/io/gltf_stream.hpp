#pragma once
// A morph-target glTF animation written frame by frame (never installed):
// write_gltf and the glTF frame sink share it, so that a sequence written
// whole or in chunks gives the same bytes.
//
// The buffer's layout is fixed by the counts alone: frame 0's positions, the
// triangles, one POSITION target per frame (frame t minus frame 0, float32),
// the key times and the weights (row t selects target t). The frames' float32
// bytes go to a temporary file as they come, with each target's bounds (the
// accessors' min and max, which glTF requires and which come first in the
// file); commit() writes the JSON, then copies the buffer after it (GLB) or
// into it as base64 (.gltf). Memory: O(#P + #F), whatever the frame count.

#include <cager/io/gltf.hpp>
#include <cager/types.hpp>

#include "internal/atomic_file.hpp"

#include <Eigen/Core>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace cager::internal {

class GltfFrameWriter {
 public:
  /// Checks the counts, faces and timing (InvalidInputError) and opens the
  /// temporary buffer file next to `path` (IoError).
  GltfFrameWriter(std::string path, Index points, Index frames, double fps, double start_frame,
                  IndexMatrixCRef F, const GltfWriteOptions& options);
  GltfFrameWriter(const GltfFrameWriter&) = delete;
  GltfFrameWriter& operator=(const GltfFrameWriter&) = delete;
  ~GltfFrameWriter();

  /// The next frames (#P by 3k, k >= 0). InvalidInputError on a shape
  /// mismatch, more frames than announced or a non-finite value.
  void write(MatrixCRef frames);
  /// Writes the file atomically once every frame came (InvalidInputError if
  /// not); the temporary buffer is removed either way.
  void commit();

 private:
  void write_frame(MatrixCRef frame);
  std::string json(std::size_t buffer_bytes, bool glb) const;

  std::string path_;
  Index points_ = 0, frames_ = 0, written_ = 0;
  double fps_ = 0, start_frame_ = 0;
  Eigen::MatrixXi F_;
  GltfWriteOptions options_;
  bool glb_ = false;
  Eigen::MatrixXd base_;                    // frame 0
  std::vector<std::array<float, 6>> bounds_;  // per target (and [0]: frame 0): min xyz, max xyz
  std::array<float, 6> base_bounds_{};
  std::unique_ptr<AtomicOutputFile> targets_;  // the targets' float32 bytes, never committed
};

}  // namespace cager::internal
