// Self-intersections: sweep and prune over the face boxes, then the exact-
// enough narrow phase of the header, every decision a signed distance against
// one length tolerance.

#include <cager/errors.hpp>
#include <cager/measures/self_intersection.hpp>
#include <cager/mesh.hpp>

#include <Eigen/Geometry>

#include "internal/parallel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

namespace cager {

namespace {

using Vec = Eigen::Vector3d;

struct Triangle {
  std::array<Vec, 3> p;
  Vec n = Vec::Zero();  ///< unit normal (zero when degenerate)
  bool degenerate = false;
};

Triangle make_triangle(const Vec& a, const Vec& b, const Vec& c, double tolerance) {
  Triangle t{{a, b, c}};
  const Vec n = (b - a).cross(c - a);
  const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  // The smallest height is twice the area over the longest edge.
  t.degenerate = !(n.norm() > tolerance * longest) || longest == 0.0;
  if (!t.degenerate) t.n = n.normalized();
  return t;
}

// Closest distance between the segments [p1, q1] and [p2, q2] (Ericson,
// Real-Time Collision Detection, 5.1.9), degenerate segments included.
double segment_distance(const Vec& p1, const Vec& q1, const Vec& p2, const Vec& q2) {
  const Vec d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= 0 && e <= 0) return r.norm();
  if (a <= 0) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 0) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0, s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1, s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + s * d1) - (p2 + t * d2)).norm();
}

// Whether x, taken in t's plane, is in the closed triangle t, within tolerance.
bool in_triangle(const Vec& x, const Triangle& t, double tolerance) {
  for (int k = 0; k < 3; ++k) {
    const Vec& u = t.p[k];
    const Vec& v = t.p[(k + 1) % 3];
    const Vec e = v - u;
    // In-plane distance of x to the edge's line, positive inside.
    if ((e.cross(x - u)).dot(t.n) < -tolerance * e.norm()) return false;
  }
  return true;
}

bool segment_meets_triangle(const Vec& p, const Vec& q, const Triangle& t, double tolerance) {
  if (t.degenerate) {  // a segment or a point: the distance to its edges
    for (int k = 0; k < 3; ++k)
      if (segment_distance(p, q, t.p[k], t.p[(k + 1) % 3]) <= tolerance) return true;
    return false;
  }
  const double dp = t.n.dot(p - t.p[0]), dq = t.n.dot(q - t.p[0]);
  if ((dp > tolerance && dq > tolerance) || (dp < -tolerance && dq < -tolerance)) return false;
  const bool p_on = std::abs(dp) <= tolerance, q_on = std::abs(dq) <= tolerance;
  if (p_on && q_on) {  // coplanar
    if (in_triangle(p, t, tolerance) || in_triangle(q, t, tolerance)) return true;
    for (int k = 0; k < 3; ++k)
      if (segment_distance(p, q, t.p[k], t.p[(k + 1) % 3]) <= tolerance) return true;
    return false;
  }
  const Vec x = p_on ? p : (q_on ? q : Vec(p + (dp / (dp - dq)) * (q - p)));
  return in_triangle(x, t, tolerance);
}

bool meet(const Triangle& a, const Triangle& b, double tolerance) {
  for (int k = 0; k < 3; ++k)
    if (segment_meets_triangle(a.p[k], a.p[(k + 1) % 3], b, tolerance) ||
        segment_meets_triangle(b.p[k], b.p[(k + 1) % 3], a, tolerance))
      return true;
  return false;
}

// Faces f and g (not degenerate) of F: do they meet beyond what they share?
bool faces_intersect(IndexMatrixCRef F, Index f, Index g, const Triangle& a, const Triangle& b,
                     double tolerance) {
  int shared = 0, ka = -1, kb = -1;  // the (last) shared corner in a and in b
  std::array<bool, 3> a_shared{}, b_shared{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (F(f, i) == F(g, j)) ++shared, ka = i, kb = j, a_shared[i] = b_shared[j] = true;
  if (shared == 0) return meet(a, b, tolerance);
  if (shared >= 3) return false;  // the same face twice: nothing beyond the shared part
  if (shared == 1) {
    const Vec &a1 = a.p[(ka + 1) % 3], &a2 = a.p[(ka + 2) % 3];
    const Vec &b1 = b.p[(kb + 1) % 3], &b2 = b.p[(kb + 2) % 3];
    return segment_meets_triangle(a1, a2, b, tolerance) || segment_meets_triangle(b1, b2, a, tolerance);
  }
  // A shared edge (u, v): only coplanar faces folded onto each other overlap.
  int ia = 0, ib = 0;
  while (a_shared[ia]) ++ia;  // a's third corner
  while (b_shared[ib]) ++ib;  // b's third corner
  const Vec& u = a.p[(ia + 1) % 3];
  const Vec& v = a.p[(ia + 2) % 3];
  const Vec& third = b.p[ib];
  if (std::abs(a.n.dot(third - u)) > tolerance) return false;
  const Vec e = v - u;
  const double side_a = e.cross(a.p[ia] - u).dot(a.n), side_b = e.cross(third - u).dot(a.n);
  return side_a * side_b > 0 && std::abs(side_b) > tolerance * e.norm();
}

}  // namespace

bool triangles_intersect(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                         const Eigen::Vector3d& b0, const Eigen::Vector3d& b1, const Eigen::Vector3d& b2,
                         double tolerance) {
  if (!(tolerance >= 0)) throw InvalidInputError("triangles_intersect: the tolerance must be >= 0");
  return meet(make_triangle(a0, a1, a2, tolerance), make_triangle(b0, b1, b2, tolerance), tolerance);
}

SelfIntersectionResult self_intersections(MatrixCRef V, IndexMatrixCRef F, const SelfIntersectionOptions& options) {
  if (V.cols() != 3 || F.cols() != 3)
    throw InvalidInputError("self_intersections: the vertices must be #V by 3 and the faces #F by 3");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw InvalidInputError("self_intersections: a face index is out of range [0, " + std::to_string(V.rows()) + ")");
  if (!(options.tolerance >= 0)) throw InvalidInputError("self_intersections: the tolerance must be >= 0");
  SelfIntersectionResult r;
  const Index nf = F.rows();
  if (nf == 0) {
    r.pairs.resize(0, 2);
    return r;
  }
  Eigen::MatrixXd used(3 * nf, 3);
  for (Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) used.row(3 * f + k) = V.row(F(f, k));
  const double tol = options.tolerance * bounding_box_diagonal(used);
  std::vector<Triangle> tri(static_cast<std::size_t>(nf));
  Eigen::MatrixXd lo(nf, 3), hi(nf, 3);
  for (Index f = 0; f < nf; ++f) {
    tri[static_cast<std::size_t>(f)] = make_triangle(V.row(F(f, 0)), V.row(F(f, 1)), V.row(F(f, 2)), tol);
    lo.row(f) = used.middleRows(3 * f, 3).colwise().minCoeff().array() - tol;
    hi.row(f) = used.middleRows(3 * f, 3).colwise().maxCoeff().array() + tol;
    if (tri[static_cast<std::size_t>(f)].degenerate) ++r.degenerate_faces;
  }
  // Sweep and prune along x: candidates are the pairs whose boxes overlap.
  std::vector<Index> order(static_cast<std::size_t>(nf));
  std::iota(order.begin(), order.end(), Index{0});
  std::sort(order.begin(), order.end(), [&](Index i, Index j) { return lo(i, 0) < lo(j, 0) || (lo(i, 0) == lo(j, 0) && i < j); });
  std::vector<std::array<Index, 2>> candidates;
  for (std::size_t s = 0; s < order.size(); ++s) {
    const Index f = order[s];
    if (tri[static_cast<std::size_t>(f)].degenerate) continue;
    for (std::size_t u = s + 1; u < order.size() && lo(order[u], 0) <= hi(f, 0); ++u) {
      const Index g = order[u];
      if (tri[static_cast<std::size_t>(g)].degenerate) continue;
      if (lo(g, 1) > hi(f, 1) || lo(f, 1) > hi(g, 1) || lo(g, 2) > hi(f, 2) || lo(f, 2) > hi(g, 2)) continue;
      candidates.push_back({std::min(f, g), std::max(f, g)});
    }
  }
  std::vector<char> hit(candidates.size(), 0);
  internal::parallel_for(static_cast<std::ptrdiff_t>(candidates.size()), [&](std::ptrdiff_t c) {
    const auto [f, g] = candidates[static_cast<std::size_t>(c)];
    hit[static_cast<std::size_t>(c)] =
        faces_intersect(F, f, g, tri[static_cast<std::size_t>(f)], tri[static_cast<std::size_t>(g)], tol);
  });
  std::vector<std::array<Index, 2>> pairs;
  for (std::size_t c = 0; c < candidates.size(); ++c)
    if (hit[c]) pairs.push_back(candidates[c]);
  std::sort(pairs.begin(), pairs.end());
  r.pairs.resize(static_cast<Index>(pairs.size()), 2);
  for (std::size_t k = 0; k < pairs.size(); ++k)
    r.pairs.row(static_cast<Index>(k)) << static_cast<int>(pairs[k][0]), static_cast<int>(pairs[k][1]);
  return r;
}

}  // namespace cager
