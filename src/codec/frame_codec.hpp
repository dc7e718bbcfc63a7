#pragma once
// The frame codec of the `.cager` container (never installed): the m by 3T
// cage unknowns of every frame, quantised with one cubic step per block of
// rows (cage vertices; Green face vectors), optionally scaled per row by
// powers of two, predicted in time and across cage edges, and stored as byte
// planes of zigzagged residuals in one zstd frame. The section layout is
// docs/file_format.md's FRAM. Also implements quantised_cages (public, in
// cager/codec/cager_file.hpp), which must agree with it to the bit.
//
// May include: codec/bytes.hpp, codec/prediction.hpp, the public codec
// header (for PackOptions), Eigen, the standard library.

#include "codec/bytes.hpp"

#include <cager/codec/cager_file.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cager::internal {

/// 2^bits - 1: the most quantisation intervals of `bits` bits.
inline std::int64_t max_level(int bits) { return (std::int64_t{1} << bits) - 1; }

/// A block of rows quantised with one cubic step: x = lo[k] + q * step.
struct QuantBlock {
  Index begin = 0, end = 0;
  std::array<double, 3> lo = {0, 0, 0};
  double step = 1.0;
};

/// The FRAM section of `cages` (m by 3T, checked): rows from `split` (the
/// cage vertex count) on form the second block; `CF` the cage's triangles,
/// whose edges the spatial predictors follow. Every predictor is tried and
/// the smallest kept.
std::string encode_frame_section(const Eigen::MatrixXd& cages, Index split, const Eigen::MatrixXi& CF,
                                 const PackOptions& options);

struct DecodedFrames {
  Eigen::MatrixXd cages;            ///< m by 3T
  int bits = 0;
  std::uint8_t predictor = 0;       ///< the predictor byte (see predictor_name)
  std::vector<QuantBlock> blocks;   ///< the cage-vertex block, then the face-vector block
  std::vector<int> shifts;          ///< per row, empty without row steps
};

/// Parses a FRAM section of `frames` frames whose row count is `split` (the
/// cage vertices) or `max_rows` (Green: with the face vectors). FormatError
/// naming `name` on anything malformed; allocations are taken from `budget`.
DecodedFrames decode_frame_section(std::string_view bytes, Index split, Index max_rows, Index frames,
                                   const Eigen::MatrixXi& CF, const std::string& name, DecodeBudget& budget);

/// The name of a predictor byte, as `cager info` prints it.
std::string predictor_name(std::uint8_t kind);

}  // namespace cager::internal
