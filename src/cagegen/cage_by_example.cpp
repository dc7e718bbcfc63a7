// Caging by example: error-driven refinement of the automatic cage (see
// cage_by_example.hpp). The wrap is built once; each round encodes, maps the
// per-point error onto the wrap and simplifies the wrap again.

#include <cager/cagegen/cage_by_example.hpp>
#include <cager/errors.hpp>
#include <cager/measures/validity.hpp>
#include <cager/timer.hpp>

#include "cagegen/rebuild.hpp"
#include "internal/parallel.hpp"
#include "internal/progress.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cager {
namespace {

/// What an encode of one cage gave.
struct Evaluation {
  Eigen::VectorXd point_error;  ///< max over frames of ||(W C_t)_i - X_ti||, absolute
  double l2_mean = 0, linf_max = 0;
  Index frames_invalid = -1;
};

Evaluation evaluate(const Sequence& seq, const CageGenResult& cage, const CageByExampleOptions& o,
                    double diag, CageByExampleTrial& trial) {
  auto t = Clock::now();
  EncodeOptions eo = o.encode;
  eo.compute_measures = false;
  eo.corrections.linf = 0.0;  // the cage's own fit is what is measured (W C_t below)
  const EncodeResult r = encode(seq, cage.C, cage.CF, eo);
  const Index n = seq.points(), T = seq.frames();
  Evaluation e;
  Eigen::MatrixXd D(n, T);  // point errors, a column per frame
  internal::parallel_for(T, [&](std::ptrdiff_t f) {
    D.col(f) = (r.W * r.cages.middleCols(3 * f, 3) - seq.frame(f)).rowwise().norm();
  });
  e.point_error = D.rowwise().maxCoeff();
  const Eigen::VectorXd sq = D.colwise().squaredNorm().transpose() / static_cast<double>(n);
  const Eigen::VectorXd mx = D.colwise().maxCoeff().transpose();
  e.l2_mean = sq.cwiseSqrt().mean() / diag;
  e.linf_max = mx.maxCoeff() / diag;
  trial.encode_ms = ms_since(t);
  if (o.check_validity) {
    t = Clock::now();
    const ValidityResult v = cage_validity(r.cages.topRows(cage.C.rows()), cage.CF, seq.X);
    e.frames_invalid = v.frames_invalid;
    trial.frames_broken = 0;
    for (Index f = 0; f < T; ++f)
      if (v.folded(f) > 0 || v.self_intersections(f) > 0) ++trial.frames_broken;
    trial.outside_max = v.outside_max;
    trial.self_intersections_max = v.self_intersections_max;
    trial.validity_ms = ms_since(t);
  }
  trial.vertices = cage.C.rows();
  trial.l2_mean = e.l2_mean;
  trial.linf_max = e.linf_max;
  trial.frames_invalid = e.frames_invalid;
  return e;
}

/// Each wrap vertex's share of the point errors: the largest error of the
/// points within its nearest-point distance plus `spread` (absolute).
Eigen::VectorXd error_on_wrap(const Mesh& wrap, MatrixCRef P, const Eigen::VectorXd& error,
                              double spread) {
  Eigen::VectorXd out(wrap.V.rows());
  internal::parallel_for(wrap.V.rows(), [&](std::ptrdiff_t v) {
    const Eigen::VectorXd d = (P.rowwise() - wrap.V.row(v)).rowwise().norm();
    const double reach = d.minCoeff() + spread;
    double best = 0;
    for (Index i = 0; i < P.rows(); ++i)
      if (d(i) <= reach) best = std::max(best, error(i));
    out(v) = best;
  });
  return out;
}

/// Whether trial a is a better choice than the current one, b: built, with
/// no more frames that fold or intersect themselves than the plain cage's
/// fit, and a lower Linf max.
bool better(const CageByExampleTrial& a, const CageByExampleTrial& b, const CageByExampleTrial& plain) {
  if (!a.built) return false;
  if (a.frames_broken > plain.frames_broken) return false;
  return a.linf_max < b.linf_max;
}

void check_options(MatrixCRef V, const Sequence& seq, const CageByExampleOptions& o) {
  if (seq.frames() == 0) throw InvalidInputError("cage_by_example: the sequence has no frames");
  if (seq.points() != V.rows())
    throw InvalidInputError("cage_by_example: the sequence has " + std::to_string(seq.points()) +
                            " points, the shape " + std::to_string(V.rows()));
  if (o.iterations < 0) throw InvalidInputError("cage_by_example: iterations must be >= 0");
  if (!(o.gain >= 0) || !std::isfinite(o.gain) || !(o.power > 0) || !std::isfinite(o.power) ||
      !(o.spread >= 0) || !std::isfinite(o.spread))
    throw InvalidInputError("cage_by_example: gain and spread must be finite and >= 0, power > 0");
}

}  // namespace

EncodeOptions lsq_encode_options() {
  EncodeOptions e;
  e.solver = Solver::lsq;
  e.inversion.regularization = Regularization::none;
  e.corrections.linf = 0.0;  // the cage's own fit
  return e;
}

CageByExampleResult cage_by_example(MatrixCRef V, IndexMatrixCRef F, const Sequence& sequence,
                                    const CageByExampleOptions& options) {
  check_options(V, sequence, options);
  const auto start = Clock::now();
  const auto progress = [&](double f) {
    internal::report_progress(options.progress, "cage by example", f, "cage_by_example");
  };
  const double steps = 1.0 + options.iterations;
  progress(0.0);
  CageGenOptions copt = options.cage;
  copt.progress = {};
  Mesh wrap;
  CageByExampleResult result;
  CageByExampleTrial first;
  auto t = Clock::now();
  result.cage = internal::build_cage_keeping_wrap(V, F, copt, wrap);
  first.build_ms = ms_since(t);
  first.built = true;
  const double diag = bounding_box_diagonal(V);
  Evaluation last = evaluate(sequence, result.cage, options, diag, first);
  result.trace.push_back(first);
  progress(1.0 / steps);

  std::vector<double> importance(static_cast<std::size_t>(wrap.V.rows()), 1.0);
  for (int k = 0; k < options.iterations; ++k) {
    const Eigen::VectorXd e = error_on_wrap(wrap, V, last.point_error, options.spread * diag);
    const double top = e.maxCoeff();
    if (!(top > 0)) break;  // exact already
    for (Index v = 0; v < wrap.V.rows(); ++v)
      importance[static_cast<std::size_t>(v)] += options.gain * std::pow(e(v) / top, options.power);
    CageByExampleTrial trial;
    t = Clock::now();
    std::optional<CageGenResult> cage =
        internal::rebuild_cage(wrap, V, F, result.cage, copt, importance, trial.problem);
    trial.build_ms = ms_since(t);
    trial.built = cage.has_value();
    if (cage) {
      last = evaluate(sequence, *cage, options, diag, trial);
      if (better(trial, result.trace[static_cast<std::size_t>(result.chosen)], result.trace.front())) {
        result.chosen = static_cast<Index>(result.trace.size());
        const CageGenTimings first_timings = result.cage.timings;
        result.cage = std::move(*cage);
        result.cage.timings.wrap = first_timings.wrap;
      }
    }
    result.trace.push_back(std::move(trial));
    progress((2.0 + k) / steps);
  }
  result.total_ms = ms_since(start);
  result.cage.timings.total = result.total_ms;
  return result;
}

}  // namespace cager
