// Enclosure of the frames: the fitted cages moved until they enclose their
// points (the derivation is in the header).

#include <cager/errors.hpp>
#include <cager/inversion/enclose.hpp>

#include "internal/panel_product.hpp"
#include "internal/parallel.hpp"
#include "internal/closest_point.hpp"
#include "internal/frame_moves.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace cager {
namespace {

/// n . (sum_k beta_k c_{v_k}) = n . q + margin, with f, beta and n frozen.
struct Constraint {
  std::array<Index, 3> v{};
  Eigen::Vector3d beta, n, q;
};

/// The constraint of point q: its closest cage point and that face's
/// outward normal; false on a face of zero area.
bool constraint_of(const internal::ClosestPoint& closest, MatrixCRef C, const Eigen::Vector3d& q,
                   Constraint& k) {
  const internal::ClosestCagePoint h = closest.of(q);
  if (h.face < 0) return false;
  const Eigen::Vector3d a = C.row(h.vertex[0]).transpose(), b = C.row(h.vertex[1]).transpose(),
                        c = C.row(h.vertex[2]).transpose();
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double area2 = n.norm();
  if (!(area2 > 0) || !std::isfinite(area2)) return false;
  k.v = {h.vertex[0], h.vertex[1], h.vertex[2]};
  k.beta = {h.weight[0], h.weight[1], h.weight[2]};
  k.n = n / area2;
  k.q = q;
  return true;
}

/// One move of the cage C under every constraint (Woodbury with H^{-1}).
void move_cage(const EnclosePrecomputation& pre, const std::vector<Constraint>& cons,
               Eigen::Ref<Eigen::MatrixXd> C) {
  const Eigen::MatrixXd& Hi = pre.H_inverse;
  const Index m = Hi.rows(), k = static_cast<Index>(cons.size());
  Eigen::MatrixXd HB(m, k);  // column a: H^{-1} sum_p beta_ap e_{v_ap}
  Eigen::MatrixXd N(k, 3);
  Eigen::VectorXd r(k);
  for (Index a = 0; a < k; ++a) {
    const Constraint& c = cons[static_cast<std::size_t>(a)];
    HB.col(a) = c.beta(0) * Hi.col(c.v[0]) + c.beta(1) * Hi.col(c.v[1]) + c.beta(2) * Hi.col(c.v[2]);
    N.row(a) = c.n.transpose();
    const Eigen::Vector3d x = c.beta(0) * C.row(c.v[0]).transpose() + c.beta(1) * C.row(c.v[1]).transpose() +
                              c.beta(2) * C.row(c.v[2]).transpose();
    r(a) = c.n.dot(c.q) + pre.margin - c.n.dot(x);
  }
  Eigen::MatrixXd G(k, k);  // A H^{-1} A^T
  for (Index b = 0; b < k; ++b) {
    const Constraint& c = cons[static_cast<std::size_t>(b)];
    for (Index a = 0; a < k; ++a) {
      const double s = c.beta(0) * HB(c.v[0], a) + c.beta(1) * HB(c.v[1], a) + c.beta(2) * HB(c.v[2], a);
      G(a, b) = s * N.row(a).dot(N.row(b));
    }
  }
  G.diagonal().array() += pre.options.softness * G.trace() / static_cast<double>(k);
  const Eigen::LLT<Eigen::MatrixXd> llt(G);  // A H^{-1} A^T + I / rho is positive definite
  if (llt.info() != Eigen::Success) return;
  const Eigen::VectorXd y = llt.solve(r);
  if (!y.allFinite()) return;
  C.noalias() += HB * (y.asDiagonal() * N);
}

struct FrameOutcome {
  Index before = 0, after = 0, rounds = 0;
  bool reverted = false;
};

FrameOutcome enclose_frame(const EnclosePrecomputation& pre, IndexMatrixCRef CF, Eigen::Ref<Eigen::MatrixXd> C,
                           MatrixCRef Q) {
  const Eigen::MatrixXd fitted = C;
  std::vector<Index> out = internal::points_outside(C, CF, Q);
  FrameOutcome o;
  o.before = static_cast<Index>(out.size());
  std::vector<Constraint> cons;
  while (!out.empty() && o.rounds < pre.options.rounds &&
         static_cast<Index>(cons.size() + out.size()) <= pre.options.max_constraints) {
    const internal::ClosestPoint closest(C, CF);
    for (const Index i : out) {
      Constraint k;
      if (constraint_of(closest, C, Q.row(i).transpose(), k)) cons.push_back(k);
    }
    if (cons.empty()) break;
    move_cage(pre, cons, C);
    out = internal::points_outside(C, CF, Q);
    ++o.rounds;
  }
  o.after = static_cast<Index>(out.size());
  if (o.after > o.before || !C.allFinite()) {
    C = fitted;
    o.after = o.before;
    o.reverted = true;
  }
  return o;
}

}  // namespace

EnclosePrecomputation precompute_enclose(MatrixCRef W, double diagonal, const EncloseOptions& options) {
  if (W.rows() == 0 || W.cols() == 0) throw InvalidInputError("enclose: the coordinates are empty");
  if (!(diagonal > 0) || !std::isfinite(diagonal))
    throw InvalidInputError("enclose: the diagonal must be positive and finite");
  if (!(options.margin >= 0) || !std::isfinite(options.margin))
    throw InvalidInputError("enclose: the margin must be >= 0");
  if (!(options.stiffness > 0) || !std::isfinite(options.stiffness))
    throw InvalidInputError("enclose: the stiffness must be positive");
  if (!(options.softness > 0) || !std::isfinite(options.softness))
    throw InvalidInputError("enclose: the softness must be positive");
  if (options.rounds < 0 || options.max_constraints < 0)
    throw InvalidInputError("enclose: rounds and max constraints must be >= 0");
  const Index m = W.cols();
  Eigen::MatrixXd H = internal::gram_lower(W);
  const double mu = options.stiffness * H.trace() / static_cast<double>(m);
  H.diagonal().array() += mu;
  const Eigen::LLT<Eigen::MatrixXd> llt(H);  // reads the lower triangle
  if (llt.info() != Eigen::Success) throw SolverError("enclose: W^T W + mu I is not positive definite");
  EnclosePrecomputation pre;
  pre.H_inverse = llt.solve(Eigen::MatrixXd::Identity(m, m));
  pre.margin = options.margin * diagonal;
  pre.options = options;
  return pre;
}

EncloseResult enclose_frames(const EnclosePrecomputation& pre, IndexMatrixCRef CF,
                             Eigen::Ref<Eigen::MatrixXd> cages, MatrixCRef Q) {
  const Index m = pre.H_inverse.rows();
  if (cages.rows() != m || cages.cols() % 3 != 0 || Q.cols() != cages.cols() || Q.rows() == 0)
    throw InvalidInputError("enclose: cages must be " + std::to_string(m) + " by 3c and the points #P by 3c (got " +
                            std::to_string(cages.rows()) + " by " + std::to_string(cages.cols()) + " and " +
                            std::to_string(Q.rows()) + " by " + std::to_string(Q.cols()) + ")");
  if (CF.cols() != 3 || CF.rows() == 0 || CF.minCoeff() < 0 || CF.maxCoeff() >= m)
    throw InvalidInputError("enclose: cage faces must be #F by 3 with indices in [0, " + std::to_string(m) + ")");
  const Index c = cages.cols() / 3;
  EncloseResult r;
  r.outside_before.resize(c);
  r.outside_after.resize(c);
  r.rounds.resize(c);
  r.reverted.resize(c);
  internal::parallel_for_dynamic(c, 1, [&](std::ptrdiff_t t) {
    const FrameOutcome o = enclose_frame(pre, CF, cages.middleCols(3 * t, 3), Q.middleCols(3 * t, 3));
    r.outside_before(t) = static_cast<int>(o.before);
    r.outside_after(t) = static_cast<int>(o.after);
    r.rounds(t) = static_cast<int>(o.rounds);
    r.reverted(t) = o.reverted ? 1 : 0;
  });
  return r;
}

void append_enclose(EncloseResult& into, const EncloseResult& next) {
  internal::append_frames(into.outside_before, next.outside_before);
  internal::append_frames(into.outside_after, next.outside_after);
  internal::append_frames(into.rounds, next.rounds);
  internal::append_frames(into.reverted, next.reverted);
}

}  // namespace cager
