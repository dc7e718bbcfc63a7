#pragma once
/// \file
/// Reading and writing a sequence whatever its container, chosen from the path.

#include <cager/mesh.hpp>

#include <string>

namespace cager {

struct SequenceReadOptions {
  /// glTF: the rate the animation is baked at (frames per second). The point
  /// caches and OBJ frames carry their own.
  double gltf_fps = 24.0;
  /// glTF: the animation to bake.
  int gltf_animation = 0;
};

/// `.pc2` → PC2 (`read_pc2`); `.mdd` → MDD (`read_mdd`); `.gltf`/`.glb` → the
/// baked animation of the first mesh (`read_gltf`, at `options.gltf_fps`);
/// anything else is a directory or a glob of OBJ frames
/// (`read_obj_sequence`). Extensions are compared case-insensitively.
Sequence read_sequence(const std::string& path, const SequenceReadOptions& options = {});

/// The containers write_sequence writes, for messages.
inline constexpr const char* kSequenceOutputFormats =
    ".pc2, .mdd, .gltf, .glb, or a folder of OBJ frames (a name without an extension, a path "
    "ending in '/', or an existing folder)";

/// Checks that write_sequence can write `path`: InvalidInputError (naming it
/// and listing kSequenceOutputFormats) for an extension no format has, such
/// as `anim.abc` or `anim.npy`. Returns true when `path` is a folder of OBJ
/// frames (ends in '/', is an existing folder, or has no extension).
bool check_sequence_output_path(const std::string& path);

/// Whether `frame` is `exact` rounded to float32 (as a point cache or glTF
/// file of those vertices stores them): every entry within 2^-23 of the
/// exact value, relatively. Shapes must agree (false otherwise).
bool is_float32_rounding(MatrixCRef frame, MatrixCRef exact);

/// One source for the reference points: when frame `reference` of the
/// sequence is the float32 rounding of the mesh's vertices `V` (a PC2 of an
/// OBJ's animation), replace it by `V`, so that everything built from the
/// reference (coordinates, the automatic cage, measures) sees the same
/// doubles as a command given the OBJ alone (`cage --mesh`, `decode`).
/// \returns whether the frame was replaced.
bool use_exact_reference(Sequence& sequence, MatrixCRef V, Index reference);

/// `.pc2` → PC2 (sample rate kPc2SceneFps / fps, start frame as given); `.mdd` → MDD
/// (times (start_frame + t) / fps); `.gltf`/`.glb` → a morph-target animation
/// with faces F, keys at (start_frame + t) / fps (`write_gltf`);
/// a folder of OBJ frames written with faces F (`write_obj_sequence`) when
/// `path` ends in '/', is an existing folder or has no extension; any other
/// extension is an InvalidInputError (`check_sequence_output_path`).
void write_sequence(const std::string& path, const Sequence& seq, IndexMatrixCRef F);

/// True when `path` names a glTF file (`.gltf` or `.glb`, any case): the
/// containers that hold a mesh's triangles along with its animation.
bool is_gltf_path(const std::string& path);

}  // namespace cager
