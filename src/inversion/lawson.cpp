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

#include "internal/frame_product.hpp"
#include "internal/matrix_source.hpp"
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

void check_options(MatrixCRef A, FrameSource& B, const LawsonOptions& o) {
  if (A.rows() != B.points() || B.frames() < 1)
    throw InvalidInputError("lawson: targets must be " + std::to_string(A.rows()) +
                            " by 3T with T >= 1 (got " + std::to_string(B.points()) + " by " +
                            std::to_string(3 * B.frames()) + ")");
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

// One weighted solve and what its point errors e_it add up to, frame by
// frame in order (never the k by T errors themselves).
struct Solve {
  LinearInverse inverse;
  double max_error = 0.0;     // max_{i,t} e_it
  double squared_sum = 0.0;   // sum_t sum_i e_it^2
  double lower_bound = 0.0;   // max_t sum_i w_i e_it^2 / sum w
  Eigen::VectorXd residual;   // per point: max_t e_it (worst) or sum_t e_it^2 (rms)
  double max_target = 0.0;    // max |B|
};

// The errors of one chunk of frames under the solve's map, accumulated.
void add_chunk_errors(Solve& s, MatrixCRef A, MatrixCRef X, MatrixCRef C, const Eigen::VectorXd& w,
                      double w_sum, FrameNorm norm) {
  const Index k = A.rows(), T = X.cols() / 3;
  const Eigen::MatrixXd Q = internal::frame_products(A, C);
  Eigen::VectorXd e2(k);
  for (Index t = 0; t < T; ++t) {
    const double* q = Q.data() + 3 * t * Q.outerStride();
    const double* x = X.data() + 3 * t * X.outerStride();
    const Index lq = Q.outerStride(), lx = X.outerStride();
    internal::parallel_for(k, [&](std::ptrdiff_t i) {
      const double d0 = x[i] - q[i], d1 = x[i + lx] - q[i + lq], d2 = x[i + 2 * lx] - q[i + 2 * lq];
      e2(i) = d0 * d0 + d1 * d1 + d2 * d2;
    });
    double frame_sum = 0.0, weighted = 0.0;
    for (Index i = 0; i < k; ++i) {
      frame_sum += e2(i);
      weighted += w(i) * e2(i);
      const double e = std::sqrt(e2(i));
      s.max_error = std::max(s.max_error, e);
      if (norm == FrameNorm::worst) s.residual(i) = std::max(s.residual(i), e);
      else s.residual(i) += e2(i);
    }
    s.squared_sum += frame_sum;
    s.lower_bound = std::max(s.lower_bound, weighted / w_sum);
  }
}

Solve weighted_solve(MatrixCRef A, FrameSource& B, Index chunk, const RegularizationTerm& term,
                     MatrixCRef initial, const Eigen::VectorXd& w, const LawsonOptions& options) {
  const Index k = A.rows(), T = B.frames();
  const Eigen::VectorXd sw = w.cwiseSqrt();
  Solve s;
  s.inverse = precompute_inverse(sw.asDiagonal() * A, term, options.inversion);
  s.inverse.M = s.inverse.M * sw.asDiagonal();
  s.residual = Eigen::VectorXd::Zero(k);
  const double w_sum = w.sum();
  // One pass over the frames, chunk by chunk; a temporal map chains from the
  // last frame of the previous chunk.
  Eigen::MatrixXd X, previous = initial;
  for (Index t0 = 0; t0 < T; t0 += chunk) {
    const Index c = std::min(chunk, T - t0);
    B.read(t0, c, X);
    if (!X.allFinite()) throw InvalidInputError("lawson: targets have NaN or Inf");
    s.max_target = std::max(s.max_target, X.cwiseAbs().maxCoeff());
    const Eigen::MatrixXd C = apply_inverse(s.inverse, X, previous, t0);
    if (s.inverse.previous.size() != 0) previous = C.rightCols(3);
    add_chunk_errors(s, A, X, C, w, w_sum, options.frame_norm);
  }
  return s;
}

}  // namespace

LawsonResult lawson_inverse(MatrixCRef A, FrameSource& B, Index chunk_frames,
                            const RegularizationTerm& term, MatrixCRef initial,
                            const LawsonOptions& options) {
  check_options(A, B, options);
  const Index k = A.rows(), T = B.frames();
  const Index chunk = chunk_frames > 0 ? std::min(chunk_frames, T) : T;
  const bool bounded = options.inversion.regularization == Regularization::none;
  LawsonResult result;
  LawsonTrace& trace = result.trace;
  Eigen::VectorXd w = Eigen::VectorXd::Ones(k);
  double best_error = 0.0;
  int without_progress = 0;
  report(options.progress, 0.0);
  for (int it = 0; it <= options.iterations; ++it) {
    Solve s = weighted_solve(A, B, chunk, term, initial, w, options);
    const double max_error = s.max_error;
    const double exact = 1e-12 * s.max_target;
    trace.max_error.push_back(max_error);
    trace.rms_error.push_back(std::sqrt(s.squared_sum / static_cast<double>(k * T)));
    if (bounded) trace.lower_bound.push_back(std::sqrt(s.lower_bound));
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
    Eigen::VectorXd r = s.residual;
    if (options.frame_norm == FrameNorm::rms) r = (r / static_cast<double>(T)).cwiseSqrt();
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

LawsonResult lawson_inverse(MatrixCRef A, MatrixCRef B, const RegularizationTerm& term,
                            MatrixCRef initial, const LawsonOptions& options) {
  if (A.rows() != B.rows() || B.cols() % 3 != 0 || B.cols() == 0)
    throw InvalidInputError("lawson: targets must be " + std::to_string(A.rows()) +
                            " by 3T with T >= 1 (got " + std::to_string(B.rows()) + " by " +
                            std::to_string(B.cols()) + ")");
  if (!B.allFinite()) throw InvalidInputError("lawson: targets have NaN or Inf");
  internal::MatrixFrameSource source(B);
  return lawson_inverse(A, source, 0, term, initial, options);
}

}  // namespace cager
