#pragma once
// The face codec of the `.cager` container (never installed): #F by 3
// triangles stored exactly, in order, as meshoptimizer's index codec plus the
// corner rotations it makes, or as byte planes of corner differences;
// whichever is smaller, zstd after either. The block layout is
// docs/file_format.md's "faces block".
//
// May include: codec/bytes.hpp, Eigen, the standard library; meshoptimizer
// stays in the .cpp.

#include "codec/bytes.hpp"

#include <cager/types.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>

namespace cager::internal {

inline constexpr std::uint8_t kFacesZstd = 0;     // int32 LE indices, then zstd
inline constexpr std::uint8_t kFacesMeshopt = 1;  // meshopt index codec + rotations, then zstd

/// The faces block of `F` (indices in [0, vertex_count)).
std::string encode_face_block(const Eigen::MatrixXi& F, int zstd_level, Index vertex_count);

/// Parses a faces block whose indices must lie in [0, vertex_count).
/// FormatError "<name>: <what>: ..." on anything malformed; every allocation
/// is taken from `budget` first.
Eigen::MatrixXi decode_face_block(std::string_view bytes, Index vertex_count, const std::string& name,
                                  const std::string& what, DecodeBudget& budget);

/// The codec byte of a faces block (its fifth byte), as `cager info` names it.
const char* face_codec_name(std::string_view block);

}  // namespace cager::internal
