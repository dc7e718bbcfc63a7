#pragma once
// The point codec of the `.cager` container (never installed): n by 3
// coordinates stored bit-exactly, as meshoptimizer's vertex codec over
// float32 or float64 records, or, for float32 data printed as decimals, as
// decimal ranks predicted from earlier mesh neighbours; zstd after either.
// The block layout is docs/file_format.md's "points block".
//
// May include: codec/bytes.hpp, codec/prediction.hpp, Eigen, the standard
// library; meshoptimizer stays in the .cpp.

#include "codec/bytes.hpp"

#include <cager/types.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>

namespace cager::internal {

inline constexpr std::uint8_t kPointsMeshopt = 1;  // meshopt vertex codec, then zstd
inline constexpr std::uint8_t kPointsDecimal = 2;  // decimal ranks from mesh neighbours (1.1), then zstd

/// The points block of `V` (n by 3, finite). With the mesh's triangles `F`
/// the decimal-rank codec is tried too and the smaller block kept; without
/// (null), the meshopt codec only.
std::string encode_point_block(const Eigen::MatrixXd& V, int zstd_level, const Eigen::MatrixXi* F = nullptr);

struct DecodedPoints {
  Eigen::MatrixXd V;       ///< n by 3
  int precision = 0;       ///< 4 or 8 bytes a stored coordinate
  int digits = 0;          ///< significant digits of float32 printed as decimals (0: none)
  std::uint8_t codec = 0;  ///< kPointsMeshopt or kPointsDecimal
};

/// Parses a points block; `F` (the mesh's decoded and checked triangles)
/// where the decimal codec is allowed. FormatError "<name>: <what>: ..." on
/// anything malformed; every allocation is taken from `budget` first.
DecodedPoints decode_point_block(std::string_view bytes, const std::string& name, const std::string& what,
                                 DecodeBudget& budget, const Eigen::MatrixXi* F = nullptr);

}  // namespace cager::internal
