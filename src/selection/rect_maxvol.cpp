// Rectangular MaxVol (Mikhalev and Oseledets 2018, Algorithm "rect_maxvol").
//
// The paper keeps C = W W_S^+ (#P by p, growing one column per added row) and
// the squared row norms L_i = ||C_i||^2. Adding row i multiplies
// det(W_S^T W_S) by 1 + L_i, and every norm drops by
// L_j -= (C_j . C_i)^2 / (1 + L_i).
// Storing and updating C costs O(#P p) per added row: at 40k points and
// several hundred unknowns that is gigabytes of memory traffic. The same
// numbers come from an m by m matrix instead. In the basis of the square
// start, b_j = F_j W_H^{-1} (the MaxVol coefficients, |b_jk| <= 1 + delta),
//   C_j . C_l = b_j M b_l^T,   M = (I + sum_{added a} b_a^T b_a)^{-1},
// and M follows each addition by one Sherman-Morrison update whose
// denominator 1 + L_i >= 1 is never small. Since M only shrinks, a norm
// computed at an earlier step is an upper bound of the current one: the
// greedy choice is exact when the largest bound is re-evaluated and still
// the largest (lazy evaluation), so most rows are never looked at again.

#include <cager/errors.hpp>
#include <cager/selection/rect_maxvol.hpp>

#include "internal/progress.hpp"

#include <algorithm>
#include <cmath>
#include <queue>
#include <string>
#include <vector>

namespace cager {

namespace {

struct Candidate {
  double norm_sq;  // upper bound of ||C_i||^2 (exact when stamp is current)
  int row;
  Index stamp;     // number of added rows when norm_sq was computed
};

// Largest bound first; ties go to the smaller row index (deterministic).
struct ByBound {
  bool operator()(const Candidate& a, const Candidate& b) const {
    if (a.norm_sq != b.norm_sq) return a.norm_sq < b.norm_sq;
    return a.row > b.row;
  }
};

}  // namespace

RectMaxVolResult rect_maxvol(MatrixCRef W, const RectMaxVolOptions& options) {
  const Index n = W.rows(), m = W.cols();
  if (m == 0 || n < m)
    throw InvalidInputError("rect_maxvol: F must have at least as many rows as columns (got " +
                            std::to_string(n) + " by " + std::to_string(m) + ")");
  if (options.rows < 0) throw InvalidInputError("rect_maxvol: rows must be >= 0");
  if (!(options.tolerance >= 0.0)) throw InvalidInputError("rect_maxvol: tolerance must be >= 0");
  const Index k = std::clamp<Index>(options.rows > 0 ? options.rows : 2 * m, m, n);

  RectMaxVolResult result;
  MaxVolOptions mo = options.maxvol;
  if (!mo.progress) mo.progress = options.progress;
  mo.keep_coefficients = true;  // the b_j below: MaxVol has computed them anyway
  result.square = maxvol(W, mo);
  const Eigen::VectorXi& square = result.square.rows;
  result.log_det_initial = 2.0 * result.square.log_volume_final;
  result.log_det_history.push_back(result.log_det_initial);

  std::vector<int> selected(square.data(), square.data() + m);
  selected.reserve(static_cast<std::size_t>(k));
  result.log_det_final = result.log_det_initial;
  if (n > m) {
    // b_j = F_j W_H^{-1}, MaxVol's coefficients (stored by columns).
    const Eigen::MatrixXd B = result.square.coefficients.transpose();  // m by n, column j = b_j^T
    if (!options.maxvol.keep_coefficients) result.square.coefficients.resize(0, 0);
    if (!B.allFinite()) throw SolverError("rect_maxvol: the square MaxVol submatrix is singular");

    std::vector<char> chosen(static_cast<std::size_t>(n), 0);
    for (int r : selected) chosen[static_cast<std::size_t>(r)] = 1;
    std::vector<Candidate> start;
    start.reserve(static_cast<std::size_t>(n - m));
    for (Index j = 0; j < n; ++j)
      if (!chosen[static_cast<std::size_t>(j)])
        start.push_back({B.col(j).squaredNorm(), static_cast<int>(j), 0});
    std::priority_queue<Candidate, std::vector<Candidate>, ByBound> heap(ByBound{}, std::move(start));

    Eigen::MatrixXd M = Eigen::MatrixXd::Identity(m, m);
    Eigen::VectorXd w(m);
    Index added = 0;
    double log_det = result.log_det_initial;
    const double stop = options.tolerance * options.tolerance;
    while (static_cast<Index>(selected.size()) < k && !heap.empty()) {
      Candidate top = heap.top();
      heap.pop();
      if (top.stamp != added) {  // stale bound: re-evaluate and requeue
        w.noalias() = M.selfadjointView<Eigen::Lower>() * B.col(top.row);
        top.norm_sq = std::max(0.0, B.col(top.row).dot(w));
        top.stamp = added;
        heap.push(top);
        continue;
      }
      // `top` has the exact largest norm of every unselected row.
      if (stop > 0.0 && top.norm_sq <= stop) {
        heap.push(top);
        break;
      }
      w.noalias() = M.selfadjointView<Eigen::Lower>() * B.col(top.row);
      const double denom = 1.0 + B.col(top.row).dot(w);
      M.selfadjointView<Eigen::Lower>().rankUpdate(w, -1.0 / denom);
      log_det += std::log(denom);
      result.log_det_history.push_back(log_det);
      selected.push_back(top.row);
      ++added;
      if (added % 32 == 0)
        internal::report_progress(options.progress, "rect_maxvol",
                                  static_cast<double>(added) / static_cast<double>(k - m));
    }
    // The paper's stopping quantity at exit: the exact largest remaining norm.
    while (!heap.empty()) {
      Candidate top = heap.top();
      heap.pop();
      if (top.stamp == added) {
        result.max_row_norm_sq = top.norm_sq;
        break;
      }
      w.noalias() = M.selfadjointView<Eigen::Lower>() * B.col(top.row);
      top.norm_sq = std::max(0.0, B.col(top.row).dot(w));
      top.stamp = added;
      heap.push(top);
    }
    result.added = added;
    result.log_det_final = log_det;
  }
  if (!options.maxvol.keep_coefficients) result.square.coefficients.resize(0, 0);
  result.rows = Eigen::Map<const Eigen::VectorXi>(selected.data(), static_cast<Index>(selected.size()));
  internal::report_progress(options.progress, "rect_maxvol", 1.0);
  return result;
}

}  // namespace cager
