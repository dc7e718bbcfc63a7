#pragma once
/// \file
/// Wavefront OBJ meshes: `v` and `f` records. Vertex order is preserved
/// exactly (row i of V is the i-th `v` line); polygons are fan-triangulated;
/// `vt`, `vn`, groups, materials and comments are ignored. The reader is
/// strict: every malformed record is a FormatError naming the file and line.

#include <cager/mesh.hpp>

#include <string>

namespace cager {

/// Reads an OBJ file. Faces may reference `v/vt/vn` and negative (relative)
/// indices. Throws IoError if unreadable, FormatError on a bad number, a
/// missing coordinate, a face index out of range, a face with < 3 corners,
/// or a non-finite coordinate.
Mesh read_obj(const std::string& path);

/// Writes V (#V by 3) and F (#F by 3, may be empty) as OBJ with `%.17g`
/// (round-trips doubles bit-exactly). Written to a temporary file then renamed.
void write_obj(const std::string& path, MatrixCRef V, IndexMatrixCRef F,
               const std::string& comment = {});

}  // namespace cager
