// MaxVol (Goreinov et al. 2010), SPEC section 3.
//
// The textbook iteration updates B = W W_H^{-1} (n by m) by a rank-one
// correction per swap: O(n m) memory traffic each, which dominates when n is
// tens of thousands of points. Most rows can never win a swap, so the swaps
// run on a candidate subset of rows (a few per column: the largest |W_ij| to
// start, the largest violating |B_ij| later), small enough to stay in cache.
// The stopping rule |B_ij| <= 1 + delta is then certified on every row of W:
// the first time by one GEMM over all rows, later by the rank-k correction
// that the k changed handles make to that B (B M^{-1}, with M = I except k
// rows, by Woodbury), so a later round costs O(n m k), not O(n m^2). Rows that
// violate the rule join the candidates and the swaps resume. The result obeys
// exactly the same rule as the plain iteration, and every swap still grows the
// volume by |B_ij| > 1 + delta.

#include <cager/errors.hpp>
#include <cager/selection/maxvol.hpp>

#include "internal/blocked_lu.hpp"
#include "internal/panel_product.hpp"
#include "internal/parallel.hpp"
#include "internal/progress.hpp"
#include "internal/rows.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

namespace cager {

namespace {

void check_input(MatrixCRef W) {
  if (W.cols() == 0 || W.rows() < W.cols())
    throw InvalidInputError("maxvol: F must have at least as many rows as columns (got " +
                            std::to_string(W.rows()) + " by " + std::to_string(W.cols()) + ")");
  if (!W.allFinite()) throw InvalidInputError("maxvol: F contains NaN or infinite values");
}

bool full_rank(const internal::PivotedLU& lu) { return lu.min_abs_pivot > 1e-13 * lu.max_abs_pivot; }

void require_full_rank(const internal::PivotedLU& lu) {
  if (!full_rank(lu))
    throw SolverError("maxvol: F is rank deficient (smallest LU pivot " +
                      std::to_string(lu.min_abs_pivot) + ", largest " +
                      std::to_string(lu.max_abs_pivot) +
                      "); the cage has unknowns that no point constrains");
}

struct SwapState {
  Index iterations = 0;
  double log_volume = 0.0;
  std::vector<double>* history = nullptr;
};

/// Plain MaxVol swaps on a (candidate) matrix whose coefficient matrix is B,
/// with the selection at rows `selected` of B. Returns the final max |B_ij|.
double swap_until_dominant(Eigen::MatrixXd& B, std::vector<int>& selected, double delta,
                           Index max_iterations, SwapState& state, const ProgressCallback& progress) {
  const Index n = B.rows(), m = B.cols();
  // Column maxima without their argument vectorise; the row of the winner is
  // found afterwards by one more pass over its column only.
  Eigen::VectorXd col_max(m);
  // Threads pay off only once B is far larger than the caches: below that,
  // waking the threads and the barrier of every swap cost more than the
  // update itself (measured: horse-gallop's 2,676 candidate rows by 351
  // columns, 0.9M entries, gain nothing on two cores; its Green system's
  // 1,049 columns, about 2M entries, swap 1.3 times faster on two).
  const bool parallel = n * m > (Index{1} << 20);
#pragma omp parallel for schedule(static) if (parallel)
  for (Index c = 0; c < m; ++c) col_max(c) = B.col(c).cwiseAbs().maxCoeff();
  Eigen::VectorXd u(n), v(m);
  while (true) {
    // Serial reduction of the per-column maxima: deterministic whatever the threads.
    Index j = 0;
    const double best = col_max.maxCoeff(&j);
    if (best <= 1.0 + delta || state.iterations >= max_iterations) return best;
    Index i = 0;
    B.col(j).cwiseAbs().maxCoeff(&i);
    const double bij = B(i, j);
    // Row i replaces row I_j: W_H' = M W_H with M = I + e_j (B[i,:] - e_j^T),
    // and Sherman-Morrison gives B' = B M^{-1} = B - B[:,j] (B[i,:] - e_j^T) / B_ij.
    // (Row I_j, which leaves the selection, gets its true coefficients too:
    // it may come back later.)
    u = B.col(j);
    v = B.row(i).transpose() / bij;
    v(j) -= 1.0 / bij;
#pragma omp parallel for schedule(static) if (parallel)
    for (Index c = 0; c < m; ++c) {
      if (v(c) != 0.0) B.col(c).noalias() -= v(c) * u;
      col_max(c) = B.col(c).cwiseAbs().maxCoeff();
    }
    selected[static_cast<std::size_t>(j)] = static_cast<int>(i);
    state.log_volume += std::log(std::abs(bij));
    state.history->push_back(state.log_volume);
    ++state.iterations;
    if (progress && state.iterations % 16 == 0) {
      const double f = std::min(0.99, static_cast<double>(state.iterations) / static_cast<double>(2 * m));
      internal::report_progress(progress, "maxvol", f);
    }
  }
}

/// Up to `per_column` rows with the largest |B_ij| in each column j, among
/// those above `threshold`, plus rows already in `into` (kept, no duplicates).
void add_candidates(MatrixCRef B, Index per_column, double threshold,
                    std::vector<char>& in_set, std::vector<int>& into) {
  const Index n = B.rows(), m = B.cols();
  std::vector<std::vector<int>> picks(static_cast<std::size_t>(m));
#pragma omp parallel for schedule(static)
  for (Index c = 0; c < m; ++c) {
    std::vector<std::pair<double, int>> top;  // min-heap of size per_column
    for (Index r = 0; r < n; ++r) {
      const double a = std::abs(B(r, c));
      if (a <= threshold) continue;
      if (static_cast<Index>(top.size()) < per_column) {
        top.emplace_back(a, static_cast<int>(r));
        std::push_heap(top.begin(), top.end(), std::greater<>());
      } else if (a > top.front().first) {
        std::pop_heap(top.begin(), top.end(), std::greater<>());
        top.back() = {a, static_cast<int>(r)};
        std::push_heap(top.begin(), top.end(), std::greater<>());
      }
    }
    for (const auto& [a, r] : top) picks[static_cast<std::size_t>(c)].push_back(r);
  }
  for (const auto& p : picks)
    for (int r : p)
      if (!in_set[static_cast<std::size_t>(r)]) {
        in_set[static_cast<std::size_t>(r)] = 1;
        into.push_back(r);
      }
}

/// B = W W_H^{-1} over every row of W, W_H = W[selection, :]. (Recomputing
/// the candidates' rows too is cheaper than gathering the other rows of a
/// column-major W and scattering their B back.)
Eigen::MatrixXd coefficients_over_all_rows(MatrixCRef W, const std::vector<int>& selection) {
  return internal::times_inverse(W, internal::gather_rows(W, selection));
}

/// B = W W_old^{-1} becomes W W_new^{-1} for a selection that differs from the
/// old one in k positions J. With M = B[new, :] (the identity but for rows J),
/// W_new = M W_old and, by Woodbury, M^{-1} = I - E_J M_JJ^{-1} (M_J - I_J):
/// one n by k by m product instead of a new n by m by m one.
void update_for_new_handles(Eigen::MatrixXd& B, const std::vector<int>& old_selection,
                            const std::vector<int>& new_selection) {
  const Index m = B.cols();
  std::vector<Index> J;
  for (Index j = 0; j < m; ++j)
    if (old_selection[static_cast<std::size_t>(j)] != new_selection[static_cast<std::size_t>(j)]) J.push_back(j);
  const Index k = static_cast<Index>(J.size());
  if (k == 0) return;
  Eigen::MatrixXd D(k, m), M_JJ(k, k), B_J(B.rows(), k);
  for (Index a = 0; a < k; ++a) {
    D.row(a) = B.row(new_selection[static_cast<std::size_t>(J[static_cast<std::size_t>(a)])]);
    D(a, J[static_cast<std::size_t>(a)]) -= 1.0;
    B_J.col(a) = B.col(J[static_cast<std::size_t>(a)]);
  }
  for (Index a = 0; a < k; ++a)
    for (Index b = 0; b < k; ++b) M_JJ(a, b) = D(a, J[static_cast<std::size_t>(b)]) + (a == b ? 1.0 : 0.0);
  const Eigen::MatrixXd correction = Eigen::PartialPivLU<Eigen::MatrixXd>(M_JJ).solve(D);
  internal::panel_product(B_J, correction, B, /*subtract=*/true);
}

}  // namespace

Eigen::VectorXi lu_pivot_rows(MatrixCRef W) {
  check_input(W);
  const internal::PivotedLU lu = internal::pivoted_lu(W);
  require_full_rank(lu);
  return lu.perm.head(W.cols());
}

namespace {

/// The start: the pivots of a row-pivoted LU of the candidate rows, which also
/// gives their B for free: with P W_c = L U and W_H = L_1 U, B_c = L L_1^{-1},
/// computed in place of the factors. The candidates are put in pivot order,
/// so that the first m are the selection; returns the log volume of that
/// selection. Throws SolverError when the candidates (all of W's rows, for
/// the start over all rows) do not span W's columns.
double start_coefficients(MatrixCRef W, std::vector<int>& candidates, Eigen::MatrixXd& B) {
  const Index m = W.cols();
  internal::PivotedLU lu = internal::pivoted_lu(internal::gather_rows(W, candidates));
  require_full_rank(lu);
  const Index nc = lu.LU.rows();
  std::vector<int> in_pivot_order(candidates.size());
  for (Index r = 0; r < nc; ++r) in_pivot_order[static_cast<std::size_t>(r)] = candidates[static_cast<std::size_t>(lu.perm(r))];
  candidates = std::move(in_pivot_order);
  B = std::move(lu.LU);
  const Eigen::MatrixXd L1 = B.topRows(m).triangularView<Eigen::UnitLower>();
  // B_c L_1 = L row block by row block: the solve is one thread's in Eigen,
  // and each row's solution depends on that row alone (fixed panels: the
  // same bits for any thread count).
  const Index rest = nc - m, panel = 2048;
  internal::parallel_for((rest + panel - 1) / panel, [&](std::ptrdiff_t p) {
    const Index first = m + static_cast<Index>(p) * panel;
    auto rows = B.middleRows(first, std::min(panel, nc - first));
    L1.triangularView<Eigen::UnitLower>().solveInPlace<Eigen::OnTheRight>(rows);
  }, rest > panel);
  B.topRows(m).setIdentity();
  return lu.log_abs_det;
}

/// The start over all rows of a tall W: the pivots of the row-pivoted LU of W,
/// and B = W W_H^{-1} over every row (rows in W's order), from the same LU.
double start_over_all_rows(MatrixCRef W, std::vector<int>& selection, Eigen::MatrixXd& B_all) {
  const Index n = W.rows(), m = W.cols();
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  const double log_volume = start_coefficients(W, order, B_all);
  selection.assign(order.begin(), order.begin() + m);
  // Rows from pivot order back to W's order, in place, one column at a time.
  internal::parallel_for(m, [&](std::ptrdiff_t c) {
    const Eigen::VectorXd column = B_all.col(c);
    for (Index r = 0; r < n; ++r) B_all(order[static_cast<std::size_t>(r)], c) = column(r);
  });
  return log_volume;
}

}  // namespace

MaxVolResult maxvol(MatrixCRef W, const MaxVolOptions& options) {
  check_input(W);
  if (!(options.delta >= 0.0)) throw InvalidInputError("maxvol: delta must be >= 0");
  const Index n = W.rows(), m = W.cols();
  // Round-off makes the identity block of B read 1 + O(eps): a floor on delta
  // keeps delta = 0 from swapping a selected row with itself forever.
  const double delta = std::max(options.delta, 1e-12);

  // A small W: the swaps run on every row. A tall one: the start is the LU
  // over all rows, whose factors give B over all rows too (certified for the
  // start); the swaps run on the rows that violate the rule (a few per
  // column, accumulated over the rounds) and the selected ones.
  const bool all_rows = n <= 8 * m;
  const Index per_column = 8;
  std::vector<char> in_set(static_cast<std::size_t>(n), 0);
  std::vector<int> candidates;
  std::vector<int> selected(static_cast<std::size_t>(m));  // positions into `candidates`
  std::vector<int> selection(static_cast<std::size_t>(m));  // rows of W
  std::vector<int> certified;  // the selection that B_all belongs to (empty: none)
  Eigen::MatrixXd B, B_all;    // B over the candidates; W W_H^{-1} over every row
  double log_volume_initial = 0.0;
  if (all_rows) {
    candidates.resize(static_cast<std::size_t>(n));
    std::iota(candidates.begin(), candidates.end(), 0);
    log_volume_initial = start_coefficients(W, candidates, B);
    std::iota(selected.begin(), selected.end(), 0);
    selection.assign(candidates.begin(), candidates.begin() + m);
  } else {
    log_volume_initial = start_over_all_rows(W, selection, B_all);
    certified = selection;
  }

  MaxVolResult result;
  result.initial_rows = Eigen::Map<const Eigen::VectorXi>(selection.data(), m);
  result.log_volume_initial = log_volume_initial;
  result.log_volume_history.push_back(log_volume_initial);
  SwapState state{.iterations = 0, .log_volume = log_volume_initial, .history = &result.log_volume_history};
  const Index max_iterations = options.max_iterations > 0 ? options.max_iterations : 100 * m;

  double best = 0.0;
  while (true) {
    if (!all_rows) {
      best = B_all.cwiseAbs().maxCoeff();  // B_all is certified for `selection` here
      if (best <= 1.0 + delta || state.iterations >= max_iterations) break;
      // The selected rows and the violating ones join the candidates; the
      // swaps resume on the certified B.
      for (int r : selection)
        if (!in_set[static_cast<std::size_t>(r)]) {
          in_set[static_cast<std::size_t>(r)] = 1;
          candidates.push_back(r);
        }
      add_candidates(B_all, per_column, 1.0 + delta, in_set, candidates);
      std::vector<int> position(static_cast<std::size_t>(n), -1);
      for (std::size_t k = 0; k < candidates.size(); ++k) position[static_cast<std::size_t>(candidates[k])] = static_cast<int>(k);
      for (Index j = 0; j < m; ++j)
        selected[static_cast<std::size_t>(j)] = position[static_cast<std::size_t>(selection[static_cast<std::size_t>(j)])];
      B = internal::gather_rows(B_all, candidates);
    }
    best = swap_until_dominant(B, selected, delta, max_iterations, state, options.progress);
    for (Index j = 0; j < m; ++j)
      selection[static_cast<std::size_t>(j)] = candidates[static_cast<std::size_t>(selected[static_cast<std::size_t>(j)])];
    if (all_rows || (state.iterations >= max_iterations && best > 1.0 + delta)) break;
    update_for_new_handles(B_all, certified, selection);
    certified = selection;
  }

  result.iterations = state.iterations;
  result.converged = best <= 1.0 + delta;
  result.max_abs_coefficient = best;
  result.log_volume_final = state.log_volume;
  result.rows = Eigen::Map<const Eigen::VectorXi>(selection.data(), m);
  if (options.keep_coefficients) {
    if (!certified.empty() && certified == selection) {
      result.coefficients = std::move(B_all);
    } else if (all_rows) {
      result.coefficients.resize(n, m);
      for (std::size_t k = 0; k < candidates.size(); ++k)
        result.coefficients.row(candidates[k]) = B.row(static_cast<Index>(k));
    } else {
      result.coefficients = coefficients_over_all_rows(W, selection);  // stopped by the bound
    }
  }
  internal::report_progress(options.progress, "maxvol", 1.0);
  return result;
}

}  // namespace cager
