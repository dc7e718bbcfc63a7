#pragma once
/// \file
/// Sequences stored as one OBJ file per frame.

#include <cager/mesh.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace cager {

/// The OBJ files of a sequence, in natural order (frame_2 before frame_10).
/// `spec` is a directory (all its `*.obj`) or a glob pattern (`*`, `?`, `[..]`
/// in the file-name part only). Throws IoError when nothing matches.
std::vector<std::string> list_obj_frames(const std::string& spec);

/// Reads every frame listed by `list_obj_frames` (in parallel); all frames
/// must have the same vertex count (FormatError naming the first file that
/// differs). fps and start_frame keep their defaults: OBJ stores no timing.
Sequence read_obj_sequence(const std::string& spec);

/// Writes one OBJ per frame into `dir` (created if needed) as
/// `<prefix>_0000.obj`, `<prefix>_0001.obj`, ... (at least 4 digits, more
/// when there are over 10000 frames), with faces F. X is n by 3T.
void write_obj_sequence(const std::string& dir, MatrixCRef X, IndexMatrixCRef F,
                        const std::string& prefix = "frame");

/// Natural order of file names: runs of digits compare by value, the rest
/// byte by byte, so "frame_2" < "frame_10". Names equal up to zero padding
/// ("f01", "f1") are ordered by plain comparison: the order is total.
bool natural_less(std::string_view a, std::string_view b);

/// Shell-style match of a whole file name: `*` any run, `?` one character,
/// `[abc]`, `[a-z]`, `[!abc]` or `[^abc]` one character of (not of) a set;
/// an unterminated `[` is literal. As in a shell, a leading '.' of the name
/// is matched only by a literal '.'.
bool glob_match(std::string_view pattern, std::string_view name);

}  // namespace cager
