// Untangling of the frames: the fitted cages moved outward and along
// themselves until they neither cross nor leave points out (the method is
// in the header).
#include <cager/errors.hpp>
#include <cager/inversion/untangle.hpp>

#include "internal/closest_point.hpp"
#include "internal/frame_moves.hpp"
#include "internal/panel_product.hpp"
#include "internal/parallel.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace cager {

namespace {

/// Area-weighted unit vertex normals (zero where the faces around cancel).
Eigen::MatrixXd vertex_normals(MatrixCRef C, IndexMatrixCRef CF) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(C.rows(), 3);
  for (Index f = 0; f < CF.rows(); ++f) {
    const Eigen::Vector3d a = C.row(CF(f, 0)), b = C.row(CF(f, 1)), c = C.row(CF(f, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a).transpose();
    for (Index k = 0; k < 3; ++k) N.row(CF(f, k)) += n;
  }
  for (Index v = 0; v < N.rows(); ++v) {
    const double len = N.row(v).norm();
    N.row(v) = len > 0 ? Eigen::RowVector3d(N.row(v) / len) : Eigen::RowVector3d::Zero();
  }
  return N;
}

/// C += the move Delta, filtered when the precomputation has a filter.
void apply_move(const UntanglePrecomputation& pre, const Eigen::MatrixXd& delta, Eigen::Ref<Eigen::MatrixXd> C) {
  if (pre.filter.size() > 0) C.noalias() += pre.filter * delta;
  else C += delta;
}

/// Step 2: umbrella steps, inward parts dropped, on the crossing faces'
/// vertices and `rings` rings around them.
void unfold(const UntanglePrecomputation& pre, IndexMatrixCRef CF, const Eigen::MatrixXi& pairs, int rings,
            Eigen::Ref<Eigen::MatrixXd> C) {
  const Index nv = C.rows();
  std::vector<char> in(static_cast<std::size_t>(nv), 0);
  for (Index k = 0; k < pairs.rows(); ++k)
    for (Index s = 0; s < 2; ++s)
      for (Index l = 0; l < 3; ++l) in[static_cast<std::size_t>(CF(pairs(k, s), l))] = 1;
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<char> grown = in;
    for (Index v = 0; v < nv; ++v)
      if (in[static_cast<std::size_t>(v)])
        for (const Index u : pre.neighbours[static_cast<std::size_t>(v)]) grown[static_cast<std::size_t>(u)] = 1;
    in = std::move(grown);
  }
  Eigen::MatrixXd next;
  for (int it = 0; it < pre.options.smoothing_steps; ++it) {
    const Eigen::MatrixXd N = vertex_normals(C, CF);
    next = C;
    for (Index v = 0; v < nv; ++v) {
      const auto& ring = pre.neighbours[static_cast<std::size_t>(v)];
      if (!in[static_cast<std::size_t>(v)] || ring.empty()) continue;
      Eigen::RowVector3d centroid = Eigen::RowVector3d::Zero();
      for (const Index u : ring) centroid += C.row(u);
      centroid /= static_cast<double>(ring.size());
      Eigen::RowVector3d d = pre.options.step * (centroid - C.row(v));
      const double inward = d.dot(N.row(v));
      if (inward < 0) d -= inward * N.row(v);
      next.row(v) += d;
    }
    apply_move(pre, next - C, C);
  }
}

/// Step 3: the points outside push their closest faces out.
void push_out(const UntanglePrecomputation& pre, IndexMatrixCRef CF, MatrixCRef Q, const std::vector<Index>& out,
              Eigen::Ref<Eigen::MatrixXd> C) {
  const Index nv = C.rows();
  const Eigen::MatrixXd N = vertex_normals(C, CF);
  Eigen::VectorXd push = Eigen::VectorXd::Zero(nv);
  {
    const internal::ClosestPoint closest(C, CF);
    for (const Index i : out) {
      const Eigen::Vector3d q = Q.row(i).transpose();
      const internal::ClosestCagePoint h = closest.of(q);
      if (h.face < 0) continue;
      const Eigen::Vector3d a = C.row(h.vertex[0]), b = C.row(h.vertex[1]), c = C.row(h.vertex[2]);
      Eigen::Vector3d n = (b - a).cross(c - a);
      const double len = n.norm();
      if (!(len > 0) || !std::isfinite(len)) continue;
      n /= len;
      const Eigen::Vector3d x = h.weight[0] * a + h.weight[1] * b + h.weight[2] * c;
      const double amount = std::max(0.0, n.dot(q - x)) + pre.margin;
      for (const int v : h.vertex) push(v) = std::max(push(v), amount);
    }
  }
  Eigen::VectorXd spread = push;
  for (Index v = 0; v < nv; ++v)
    for (const Index u : pre.neighbours[static_cast<std::size_t>(v)])
      spread(v) = std::max(spread(v), pre.options.spread * push(u));
  apply_move(pre, spread.asDiagonal() * N, C);
}

/// Rounds without a better one after which a frame is given up.
constexpr int kPatience = 8;

struct FrameOutcome {
  Index outside_before = 0, outside_after = 0, crossings_before = 0, crossings_after = 0, rounds = 0;
  double relaxed = 1, change = 0;
};

FrameOutcome untangle_frame(const UntanglePrecomputation& pre, MatrixCRef W, IndexMatrixCRef CF,
                            Eigen::Ref<Eigen::MatrixXd> C, MatrixCRef Q) {
  const UntangleOptions& o = pre.options;
  FrameOutcome r;
  Eigen::MatrixXi pairs = self_intersections(C, CF, o.intersection).pairs;
  std::vector<Index> out = internal::points_outside(C, CF, Q);
  r.outside_before = r.outside_after = static_cast<Index>(out.size());
  r.crossings_before = r.crossings_after = pairs.rows();
  const Eigen::MatrixXd fitted = C;
  Eigen::MatrixXd best = C;
  Index best_score = r.outside_before + r.crossings_before;
  int since_best = 0;
  for (int round = 0; best_score > 0 && round < o.rounds && since_best < kPatience; ++round) {
    if (pairs.rows() > 0) {
      unfold(pre, CF, pairs, o.rings + round / 4, C);
      out = internal::points_outside(C, CF, Q);
    }
    if (!out.empty()) push_out(pre, CF, Q, out, C);
    r.rounds = round + 1;
    if (!C.allFinite()) break;
    pairs = self_intersections(C, CF, o.intersection).pairs;
    out = internal::points_outside(C, CF, Q);
    const Index score = static_cast<Index>(out.size()) + pairs.rows();
    ++since_best;
    if (score < best_score) {
      best = C;
      best_score = score;
      since_best = 0;
    }
  }
  // A frame not made valid keeps its fit: a partial untangling moves the
  // cage away from the points without giving a valid cage.
  if (best_score > 0) {
    C = fitted;
    r.relaxed = 0;
    return r;
  }
  r.outside_after = r.crossings_after = 0;
  // A valid frame moved back toward its fit as far as it stays valid: the
  // least fraction of the move (bisection) that keeps it so.
  if (r.rounds > 0 && o.relax_steps > 0) {
    const Eigen::MatrixXd move = best - fitted;
    double lo = 0, hi = 1;
    Eigen::MatrixXd trial;
    for (int k = 0; k < o.relax_steps; ++k) {
      const double mid = 0.5 * (lo + hi);
      trial = fitted + mid * move;
      const bool valid = self_intersections(trial, CF, o.intersection).pairs.rows() == 0 &&
                         internal::points_outside(trial, CF, Q).empty();
      (valid ? hi : lo) = mid;
      if (valid) best = trial;
    }
    r.relaxed = hi;
  }
  if (r.rounds > 0) {
    r.change = (W * (best - fitted)).rowwise().norm().maxCoeff() / pre.diagonal;
    if (o.max_change > 0 && r.change > o.max_change) {
      C = fitted;
      r.relaxed = 0;
      r.outside_after = r.outside_before;
      r.crossings_after = r.crossings_before;
      return r;
    }
  }
  C = best;
  return r;
}

}  // namespace

UntanglePrecomputation precompute_untangle(MatrixCRef W, IndexMatrixCRef CF, double diagonal,
                                           const UntangleOptions& options) {
  const Index vertices = W.cols();
  if (W.rows() == 0 || vertices == 0) throw InvalidInputError("untangle: the coordinates are empty");
  if (vertices <= 0 || CF.cols() != 3 || CF.rows() == 0 || CF.minCoeff() < 0 || CF.maxCoeff() >= vertices)
    throw InvalidInputError("untangle: cage faces must be #F by 3 with indices in [0, " + std::to_string(vertices) +
                            ")");
  if (!(diagonal > 0) || !std::isfinite(diagonal))
    throw InvalidInputError("untangle: the diagonal must be positive and finite");
  if (!(options.margin >= 0) || !std::isfinite(options.margin))
    throw InvalidInputError("untangle: the margin must be >= 0");
  if (options.rounds < 0 || options.smoothing_steps < 0 || options.rings < 0 || options.relax_steps < 0)
    throw InvalidInputError("untangle: rounds, smoothing steps, rings and relax steps must be >= 0");
  if (!(options.step > 0 && options.step <= 1)) throw InvalidInputError("untangle: the step must be in (0, 1]");
  if (!(options.spread >= 0 && options.spread <= 1)) throw InvalidInputError("untangle: the spread must be in [0, 1]");
  if (!(options.intersection.tolerance >= 0)) throw InvalidInputError("untangle: the tolerance must be >= 0");
  if (!(options.stiffness >= 0) || !std::isfinite(options.stiffness))
    throw InvalidInputError("untangle: the stiffness must be >= 0");
  if (!(options.max_change >= 0) || !std::isfinite(options.max_change))
    throw InvalidInputError("untangle: the max change must be >= 0");
  UntanglePrecomputation pre;
  if (options.stiffness > 0) {
    Eigen::MatrixXd H = internal::gram_lower(W);
    const double mu = options.stiffness * H.trace() / static_cast<double>(vertices);
    H.diagonal().array() += mu;
    const Eigen::LLT<Eigen::MatrixXd> llt(H);  // reads the lower triangle
    if (llt.info() != Eigen::Success || !(mu > 0))
      throw SolverError("untangle: W^T W + mu I is not positive definite");
    pre.filter = mu * llt.solve(Eigen::MatrixXd::Identity(vertices, vertices));
  }
  pre.neighbours.resize(static_cast<std::size_t>(vertices));
  for (Index f = 0; f < CF.rows(); ++f)
    for (Index k = 0; k < 3; ++k) {
      auto& ring = pre.neighbours[static_cast<std::size_t>(CF(f, k))];
      ring.push_back(CF(f, (k + 1) % 3));
      ring.push_back(CF(f, (k + 2) % 3));
    }
  for (auto& ring : pre.neighbours) {
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  }
  pre.margin = options.margin * diagonal;
  pre.diagonal = diagonal;
  pre.options = options;
  return pre;
}

UntangleResult untangle_frames(const UntanglePrecomputation& pre, MatrixCRef W, IndexMatrixCRef CF,
                               Eigen::Ref<Eigen::MatrixXd> cages, MatrixCRef Q) {
  const Index nv = static_cast<Index>(pre.neighbours.size());
  if (W.cols() != nv || W.rows() != Q.rows())
    throw InvalidInputError("untangle: the coordinates must be #P by " + std::to_string(nv) + " (got " +
                            std::to_string(W.rows()) + " by " + std::to_string(W.cols()) + ")");
  if (cages.rows() != nv || cages.cols() % 3 != 0 || Q.cols() != cages.cols() || Q.rows() == 0)
    throw InvalidInputError("untangle: cages must be " + std::to_string(nv) + " by 3c and the points #P by 3c (got " +
                            std::to_string(cages.rows()) + " by " + std::to_string(cages.cols()) + " and " +
                            std::to_string(Q.rows()) + " by " + std::to_string(Q.cols()) + ")");
  if (CF.cols() != 3 || CF.rows() == 0 || CF.minCoeff() < 0 || CF.maxCoeff() >= nv)
    throw InvalidInputError("untangle: cage faces must be #F by 3 with indices in [0, " + std::to_string(nv) + ")");
  const Index c = cages.cols() / 3;
  UntangleResult r;
  r.outside_before.resize(c);
  r.outside_after.resize(c);
  r.crossings_before.resize(c);
  r.crossings_after.resize(c);
  r.rounds.resize(c);
  r.kept.resize(c);
  r.change.resize(c);
  internal::parallel_for_dynamic(c, 1, [&](std::ptrdiff_t t) {
    const FrameOutcome o = untangle_frame(pre, W, CF, cages.middleCols(3 * t, 3), Q.middleCols(3 * t, 3));
    r.outside_before(t) = static_cast<int>(o.outside_before);
    r.outside_after(t) = static_cast<int>(o.outside_after);
    r.crossings_before(t) = static_cast<int>(o.crossings_before);
    r.crossings_after(t) = static_cast<int>(o.crossings_after);
    r.rounds(t) = static_cast<int>(o.rounds);
    r.kept(t) = o.relaxed;
    r.change(t) = o.change;
  });
  return r;
}

void append_untangle(UntangleResult& into, const UntangleResult& next) {
  internal::append_frames(into.outside_before, next.outside_before);
  internal::append_frames(into.outside_after, next.outside_after);
  internal::append_frames(into.crossings_before, next.crossings_before);
  internal::append_frames(into.crossings_after, next.crossings_after);
  internal::append_frames(into.rounds, next.rounds);
  internal::append_frames(into.kept, next.kept);
  internal::append_frames(into.change, next.change);
}

}  // namespace cager
