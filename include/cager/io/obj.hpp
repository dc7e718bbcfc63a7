#pragma once
/// \file
/// Wavefront OBJ meshes: `v` and `f` records. Vertex order is preserved
/// exactly (row i of V is the i-th `v` line); polygons are fan-triangulated;
/// `vt`, `vn`, groups, materials and comments are ignored. The reader is
/// strict: every malformed record is a FormatError naming the file and line.

#include <cager/mesh.hpp>

#include <string>

namespace cager {

/// Reads an OBJ file. A `v` record has x y z and optionally w and/or r g b
/// (3 to 7 numbers; the extra ones are checked and ignored). Faces may
/// reference `v`, `v/vt`, `v/vt/vn` or `v//vn` and negative (relative)
/// indices. `#` starts a comment anywhere on a line; CRLF is accepted;
/// records that carry nothing cager uses (vt, vn, o, g, s, usemtl, mtllib,
/// l, p, free-form geometry...) are skipped, any other keyword is an error;
/// `\` line continuations are not supported. Throws IoError if unreadable,
/// FormatError on a bad number, a missing coordinate, a face index out of
/// range or zero, a face with < 3 corners, a non-finite coordinate or an
/// unknown record.
Mesh read_obj(const std::string& path);

/// Writes V (#V by 3) and F (#F by 3, may be empty) as OBJ with `%.17g`
/// (round-trips doubles bit-exactly). Written to a temporary file then renamed.
void write_obj(const std::string& path, MatrixCRef V, IndexMatrixCRef F,
               const std::string& comment = {});

}  // namespace cager
