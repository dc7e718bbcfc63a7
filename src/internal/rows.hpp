#pragma once
// Row gathers: the handle rows W_H = W[rows, :] and their frames b_t.

#include <Eigen/Core>

#include "internal/parallel.hpp"

#include <cstddef>

namespace cager::internal {

/// A[rows, :] in the order of `rows` (an Eigen integer vector or a
/// std::vector<int>). Column by column: each column of the column-major A is
/// read where the rows fall and each column of the result written in order
/// (copying row by row instead strides through A once per row, about twice
/// as slow at 8,431 by 1,049). Columns run in parallel once the copy is
/// large; it is a copy, so the bytes are the same for any thread count.
template <typename Rows>
Eigen::MatrixXd gather_rows(const Eigen::Ref<const Eigen::MatrixXd>& A, const Rows& rows) {
  const auto k = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd S(k, A.cols());
  const bool parallel = k * A.cols() > (Eigen::Index{1} << 18);
  parallel_for(
      A.cols(),
      [&](std::ptrdiff_t c) {
        const double* a = A.col(c).data();
        double* s = S.col(c).data();
        for (Eigen::Index i = 0; i < k; ++i) s[i] = a[rows[static_cast<std::size_t>(i)]];
      },
      parallel);
  return S;
}

}  // namespace cager::internal
