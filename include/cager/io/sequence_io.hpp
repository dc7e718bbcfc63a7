#pragma once
/// \file
/// Reading and writing a sequence whatever its container, chosen from the path.

#include <cager/mesh.hpp>

#include <string>

namespace cager {

/// `.pc2` → PC2 (`read_pc2`); `.mdd` → MDD (`read_mdd`); anything else is a
/// directory or a glob of OBJ frames (`read_obj_sequence`). Extensions are
/// compared case-insensitively.
Sequence read_sequence(const std::string& path);

/// `.pc2` → PC2 (sample rate kPc2SceneFps / fps, start frame as given); `.mdd` → MDD
/// (times (start_frame + t) / fps); anything else is a directory of OBJ
/// frames written with faces F (`write_obj_sequence`).
void write_sequence(const std::string& path, const Sequence& seq, IndexMatrixCRef F);

}  // namespace cager
