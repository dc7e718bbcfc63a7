#pragma once
// Integer prediction shared by the point and frame codecs (never installed):
// the earlier mesh neighbours a decoder has already decoded when it reaches a
// point (or a cage row), and the exact rounding encoder and decoder agree on.
//
// May include: the standard library and cager/types.hpp.

#include <cager/types.hpp>

#include <cstdint>
#include <vector>

namespace cager::internal {

// Exact sums of any number of 64-bit values (GCC and Clang).
__extension__ typedef __int128 Int128;

/// round(s / c) for c > 0, halves away from zero, in exact integer arithmetic
/// (encoder and decoder must agree to the bit).
template <typename I>
I round_div(I s, I c) {
  return s >= 0 ? (2 * s + c) / (2 * c) : -((-2 * s + c) / (2 * c));
}

/// For each of `n` elements, its neighbours with a smaller index through the
/// triangles `F` (#F by 3, indices below n), sorted and unique, in
/// compressed rows: those of i are list[offsets[i], offsets[i + 1]).
/// A triangle with a repeated vertex gives no self-neighbour.
struct EarlierNeighbours {
  std::vector<std::uint32_t> offsets, list;
  std::uint32_t begin(std::size_t i) const { return offsets[i]; }
  std::uint32_t end(std::size_t i) const { return offsets[i + 1]; }
  bool empty(std::size_t i) const { return offsets[i] == offsets[i + 1]; }
};
EarlierNeighbours earlier_neighbours(Index n, IndexMatrixCRef F);

}  // namespace cager::internal
