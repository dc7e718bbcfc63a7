#pragma once
/// \file
/// Sequences stored as one OBJ file per frame.

#include <cager/mesh.hpp>

#include <string>
#include <vector>

namespace cager {

/// The OBJ files of a sequence, in natural order (frame_2 before frame_10).
/// `spec` is a directory (all its `*.obj`) or a glob pattern (`*`, `?`, `[..]`
/// in the file-name part only). Throws IoError when nothing matches.
std::vector<std::string> list_obj_frames(const std::string& spec);

/// Reads every frame listed by `list_obj_frames`; all frames must have the
/// same vertex count (FormatError naming the first file that differs).
Sequence read_obj_sequence(const std::string& spec);

/// Writes one OBJ per frame into `dir` (created if needed) as
/// `<prefix>_0000.obj`, `<prefix>_0001.obj`, ..., with faces F.
void write_obj_sequence(const std::string& dir, MatrixCRef X, IndexMatrixCRef F,
                        const std::string& prefix = "frame");

}  // namespace cager
