#pragma once
/// \file
/// glTF 2.0 (`.gltf` with embedded or external buffers, `.glb`): reading a
/// mesh and baking its animation to a point sequence, and writing a point
/// sequence as a morph-target animation that any glTF viewer plays.
///
/// Baking follows the glTF 2.0 specification (section 3.7 "Concepts:
/// Animations", 3.8 "Skins"): node TRS channels sampled with STEP, LINEAR
/// (spherical linear for rotations) or CUBICSPLINE interpolation, morph
/// weights applied to the primitive's POSITION targets, then linear blend
/// skinning with `global(joint) * inverseBindMatrix`; positions are in world
/// space. Vertex order is the order stored in the primitive: nothing is welded.

#include <cager/mesh.hpp>

#include <cstdint>
#include <string>
#include <string_view>

namespace cager {

struct GltfBakeOptions {
  /// Sample rate of the baked sequence (frames per second).
  double fps = 24.0;
  /// Frames to bake from the animation's first key time; 0: up to its last key.
  Index frames = 0;
  /// Index of the animation to bake (a file without animations gives one frame).
  int animation = 0;
  /// Bounds on the bake, checked before anything is allocated: a few bytes of
  /// key times can announce any duration, so a file whose bake would exceed
  /// either is a FormatError naming it (bake fewer frames, or at a lower fps).
  Index max_frames = 1'000'000;
  /// Bytes of the baked positions (8 * 3 * n * frames), 4 GiB by default.
  std::uint64_t max_bake_bytes = std::uint64_t{1} << 32;
};

/// A baked glTF animation.
struct GltfAnimation {
  /// The first baked frame (n by 3, world space) and the primitive's
  /// triangles (strips and fans triangulated, 0 by 3 for points).
  Mesh mesh;
  /// n by 3T world-space positions at t_0 + k / fps (`fps` as baked,
  /// `start_frame` = t_0 * fps).
  Sequence sequence;
  std::string animation_name;
  bool skinned = false;  ///< the mesh's node has a skin
  Index morph_targets = 0;
};

/// Reads the first mesh primitive with a POSITION attribute (of the first
/// node that instances a mesh, scene order; of mesh 0 if no node does) and
/// bakes the chosen animation. Throws IoError if the file cannot be read,
/// FormatError (naming the file) on malformed glTF, missing or out-of-range
/// accessors, key times that are not finite or beyond 10^7 s (about 116
/// days), a bake beyond the options' bounds, or an animation that cannot be
/// sampled.
GltfAnimation read_gltf(const std::string& path, const GltfBakeOptions& options = {});

/// The same from the bytes of a `.glb` or `.gltf` file (told apart by the
/// GLB magic); `name` prefixes errors. External buffers are not resolved.
GltfAnimation parse_gltf(std::string_view bytes, const std::string& name,
                         const GltfBakeOptions& options = {});

enum class GltfInterpolation {
  step,    ///< each frame holds until the next (exact at every frame time)
  linear,  ///< positions blend linearly between frames
};

struct GltfWriteOptions {
  GltfInterpolation interpolation = GltfInterpolation::linear;
  /// Write a `.glb` container; by default chosen from the path's extension.
  enum class Container { from_extension, gltf, glb } container = Container::from_extension;
};

/// Writes the sequence (n by 3T) with faces F (#F by 3, may be empty: points)
/// as one mesh whose base is frame 0 and which has one POSITION morph target
/// per frame (frame t minus frame 0, float32), played by a weights animation
/// with a key at every frame time (start_frame + t) / fps. `.gltf` embeds its
/// buffer as base64. Written atomically; InvalidInputError on bad shapes or
/// non-finite values, IoError on failure.
void write_gltf(const std::string& path, const Sequence& sequence, IndexMatrixCRef F,
                const GltfWriteOptions& options = {});

}  // namespace cager
