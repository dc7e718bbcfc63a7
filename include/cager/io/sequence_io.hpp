#pragma once
/// \file
/// Reading and writing a sequence whatever its container, chosen from the path.

#include <cager/mesh.hpp>

#include <string>

namespace cager {

/// `.pc2` → PC2; `.mdd` → MDD; a directory or a glob → OBJ per frame.
Sequence read_sequence(const std::string& path);

/// `.pc2` → PC2; `.mdd` → MDD; anything else is a directory of OBJ frames
/// written with faces F.
void write_sequence(const std::string& path, const Sequence& seq, IndexMatrixCRef F);

}  // namespace cager
