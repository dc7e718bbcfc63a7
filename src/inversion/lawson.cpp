// Lawson's reweighted least squares with one weight per point.
//
// Solve k (k = 0, 1, ...) fits every frame with the weights w^k:
//   C_t = argmin sum_i w_i ||(A C - b_t)_i||^2 (+ the regularization),
// which is the plain fit of diag(sqrt(w)) A against diag(sqrt(w)) b_t, so
// precompute_inverse of the weighted matrix gives a map W_w, and
// W = W_w diag(sqrt(w)) maps the unweighted targets. The residuals
// e_it = ||(A C_t - b_t)_i|| of all frames come from two products (C = W B,
// then A C - B) by row panels, and each point's residual r_i (its worst
// frame, or its root mean square) updates
//   w_i <- w_i r_i^p,  normalised to mean 1,  floored at `weight_floor`.
//
// Lawson's monotonicity (Cline 1972), which holds for p = 1, the rms norm and
// no regularization: with sum w = 1 and E_k^2 = sum_i w_i r_i^2 at the
// weighted optimum, the orthogonality of the weighted residual gives
// E_k^2 = sum_i w_i <r_i, r_i(x)> <= sum_i w_i |r_i| |r_i(x)| for any x, and
// Cauchy-Schwarz twice gives E_k <= E_{k+1}: the weighted errors rise toward
// the minimax error. The largest error itself need not fall at every solve,
// so the best solve is kept; the mean error it may cost is bounded by
// `rms_budget`.

#include <cager/errors.hpp>
#include <cager/inversion/lawson.hpp>

#include "internal/panel_product.hpp"
#include "internal/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace cager {

std::string to_string(FrameNorm norm) {
  switch (norm) {
    case FrameNorm::worst: return "worst";
    case FrameNorm::rms: return "rms";
  }
  return "?";
}

FrameNorm parse_frame_norm(std::string_view name) {
  if (name == "worst") return FrameNorm::worst;
  if (name == "rms") return FrameNorm::rms;
  throw InvalidInputError("unknown frame norm '" + std::string(name) + "' (expected worst or rms)");
}

namespace {

void check_options(MatrixCRef A, MatrixCRef B, const LawsonOptions& o) {
  if (A.rows() != B.rows() || B.cols() % 3 != 0 || B.cols() == 0)
    throw InvalidInputError("lawson: targets must be " + std::to_string(A.rows()) +
                            " by 3T with T >= 1 (got " + std::to_string(B.rows()) + " by " +
                            std::to_string(B.cols()) + ")");
  if (!B.allFinite()) throw InvalidInputError("lawson: targets have NaN or Inf");
  if (o.iterations < 0) throw InvalidInputError("lawson: iterations must be >= 0");
  if (!(o.exponent > 0.0 && std::isfinite(o.exponent)))
    throw InvalidInputError("lawson: exponent must be finite and > 0");
  if (!(o.tolerance >= 0.0 && o.tolerance < 1.0))
    throw InvalidInputError("lawson: tolerance must be in [0, 1)");
  if (o.patience < 1) throw InvalidInputError("lawson: patience must be >= 1");
  if (!(o.rms_budget >= 0.0)) throw InvalidInputError("lawson: rms budget must be >= 0");
  if (!(o.weight_floor >= 0.0 && o.weight_floor < 1.0))
    throw InvalidInputError("lawson: weight floor must be in [0, 1)");
}

void report(const ProgressCallback& progress, double f) {
  if (progress && !progress("lawson", f)) throw Cancelled("lawson: cancelled");
}

// One weighted solve and its residuals.
struct Solve {
  LinearInverse inverse;
  Eigen::MatrixXd E;  // k by T point errors e_it
};

Solve weighted_solve(MatrixCRef A, MatrixCRef B, const RegularizationTerm& term, MatrixCRef initial,
                     const Eigen::VectorXd& w, const InversionOptions& inversion) {
  const Index k = A.rows(), T = B.cols() / 3;
  const Eigen::VectorXd sw = w.cwiseSqrt();
  Solve s;
  s.inverse = precompute_inverse(sw.asDiagonal() * A, term, inversion);
  s.inverse.M = s.inverse.M * sw.asDiagonal();
  const Eigen::MatrixXd C = apply_inverse(s.inverse, B, initial);
  Eigen::MatrixXd R = B;
  internal::panel_product(A, C, R, /*subtract=*/true);  // B - A C
  s.E.resize(k, T);
  internal::parallel_for(k, [&](std::ptrdiff_t i) {
    for (Index t = 0; t < T; ++t) s.E(i, t) = R.row(i).segment(3 * t, 3).norm();
  });
  return s;
}

}  // namespace

LawsonResult lawson_inverse(MatrixCRef A, MatrixCRef B, const RegularizationTerm& term,
                            MatrixCRef initial, const LawsonOptions& options) {
  check_options(A, B, options);
  const Index k = A.rows(), T = B.cols() / 3;
  const bool bounded = options.inversion.regularization == Regularization::none;
  LawsonResult result;
  LawsonTrace& trace = result.trace;
  Eigen::VectorXd w = Eigen::VectorXd::Ones(k);
  const double exact = 1e-12 * B.cwiseAbs().maxCoeff();
  double best_error = 0.0;
  int without_progress = 0;
  report(options.progress, 0.0);
  for (int it = 0; it <= options.iterations; ++it) {
    Solve s = weighted_solve(A, B, term, initial, w, options.inversion);
    const double max_error = s.E.maxCoeff();
    trace.max_error.push_back(max_error);
    trace.rms_error.push_back(std::sqrt(s.E.squaredNorm() / static_cast<double>(k * T)));
    if (bounded) {
      const Eigen::VectorXd weighted = (w.transpose() * s.E.cwiseAbs2()).transpose() / w.sum();
      trace.lower_bound.push_back(std::sqrt(weighted.maxCoeff()));
    }
    if (it > 0 && trace.rms_error.back() > (1.0 + options.rms_budget) * trace.rms_error.front()) {
      trace.over_budget = true;
      break;
    }
    const bool progress = it == 0 || max_error < best_error * (1.0 - options.tolerance);
    if (it == 0 || max_error < best_error) {
      best_error = max_error;
      trace.best = it;
      trace.weights = w;
      result.inverse = std::move(s.inverse);
    }
    without_progress = progress ? 0 : without_progress + 1;
    if (without_progress >= options.patience) {
      trace.stalled = it < options.iterations;
      break;
    }
    report(options.progress, static_cast<double>(it + 1) / (options.iterations + 1));
    // An exact fit (to round-off) has nothing to reweight.
    if (max_error <= exact || it == options.iterations) break;

    // Reweight from this solve's residuals (not the best's: Lawson's update
    // follows its own sequence).
    Eigen::VectorXd r(k);
    if (options.frame_norm == FrameNorm::worst) r = s.E.rowwise().maxCoeff();
    else r = (s.E.cwiseAbs2().rowwise().sum() / static_cast<double>(T)).cwiseSqrt();
    // Residuals relative to the largest keep r^p in range for any p.
    r /= r.maxCoeff();
    w = w.cwiseProduct(r.array().pow(options.exponent).matrix());
    w /= w.mean();
    w = w.cwiseMax(options.weight_floor);
    w /= w.mean();
  }
  report(options.progress, 1.0);
  return result;
}

}  // namespace cager
