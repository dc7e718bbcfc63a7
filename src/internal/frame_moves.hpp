#pragma once
// What the per-frame moves of the fitted cages (enclose.cpp, untangle.cpp)
// share: the points a cage leaves outside, and the appending of per-frame
// outcomes chunk by chunk.

#include <cager/measures/fast_winding.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <utility>
#include <vector>

namespace cager::internal {

/// The points of Q outside the cage (C, CF): w <= 1/2, as cage_validity counts.
inline std::vector<Index> points_outside(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef Q) {
  const Eigen::VectorXd w = fast_winding_numbers(C, CF, Q).winding;
  std::vector<Index> out;
  for (Index i = 0; i < w.size(); ++i)
    if (!(w(i) > 0.5)) out.push_back(i);
  return out;
}

/// a = [a; b], for the per-frame vectors of consecutive chunks.
template <typename Vector>
void append_frames(Vector& a, const Vector& b) {
  Vector joined(a.size() + b.size());
  joined << a, b;
  a = std::move(joined);
}

}  // namespace cager::internal
