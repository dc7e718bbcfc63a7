#pragma once
// Row gathers: the handle rows W_H = W[rows, :] and their frames b_t.

#include <Eigen/Core>

#include <cstddef>

namespace cager::internal {

/// A[rows, :] in the order of `rows` (an Eigen integer vector or a
/// std::vector<int>). Each row of a column-major A is a strided copy: fine
/// for the m or a few thousand rows that are ever gathered.
template <typename Rows>
Eigen::MatrixXd gather_rows(const Eigen::Ref<const Eigen::MatrixXd>& A, const Rows& rows) {
  const auto k = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd S(k, A.cols());
  for (Eigen::Index i = 0; i < k; ++i) S.row(i) = A.row(rows[static_cast<std::size_t>(i)]);
  return S;
}

}  // namespace cager::internal
