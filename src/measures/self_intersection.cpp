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
  std::array<double, 3> reach{};  ///< tolerance |p[k + 1] - p[k]|: in_triangle's margin
  std::array<Vec, 3> inward{};    ///< n x (p[k + 1] - p[k]): in the plane, toward the inside, that edge long
  Vec n = Vec::Zero();  ///< unit normal (zero when degenerate)
  bool degenerate = false;
};

Triangle make_triangle(const Vec& a, const Vec& b, const Vec& c, double tolerance) {
  Triangle t{{a, b, c}};
  const std::array<Vec, 3> edge{b - a, c - b, a - c};
  std::array<double, 3> length{};
  for (std::size_t k = 0; k < 3; ++k) {
    length[k] = edge[k].norm();
    t.reach[k] = tolerance * length[k];
  }
  const Vec n = edge[0].cross(c - a);
  const double longest = std::max({length[0], length[1], length[2]});
  // The smallest height is twice the area over the longest edge.
  t.degenerate = !(n.norm() > tolerance * longest) || longest == 0.0;
  if (!t.degenerate) {
    t.n = n.normalized();
    for (std::size_t k = 0; k < 3; ++k) t.inward[k] = t.n.cross(edge[k]);
  }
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

// Whether x, taken in t's plane, is in the closed triangle t, within the
// tolerance its edges' reach was made with.
bool in_triangle(const Vec& x, const Triangle& t) {
  for (std::size_t k = 0; k < 3; ++k)
    // In-plane distance of x to the edge's line (times its length), positive
    // inside: (e x (x - p)) . n = (n x e) . (x - p), one dot product an edge.
    if (t.inward[k].dot(x - t.p[k]) < -t.reach[k]) return false;
  return true;
}

/// Signed distance of x to the plane of t (not degenerate).
double plane_distance(const Vec& x, const Triangle& t) { return t.n.dot(x - t.p[0]); }

// The segment [p, q] against t (not degenerate), dp and dq their plane_distance.
bool segment_meets_plane_triangle(const Vec& p, const Vec& q, double dp, double dq, const Triangle& t,
                                  double tolerance) {
  if ((dp > tolerance && dq > tolerance) || (dp < -tolerance && dq < -tolerance)) return false;
  const bool p_on = std::abs(dp) <= tolerance, q_on = std::abs(dq) <= tolerance;
  if (p_on && q_on) {  // coplanar
    if (in_triangle(p, t) || in_triangle(q, t)) return true;
    for (int k = 0; k < 3; ++k)
      if (segment_distance(p, q, t.p[k], t.p[(k + 1) % 3]) <= tolerance) return true;
    return false;
  }
  const Vec x = p_on ? p : (q_on ? q : Vec(p + (dp / (dp - dq)) * (q - p)));
  return in_triangle(x, t);
}

bool segment_meets_triangle(const Vec& p, const Vec& q, const Triangle& t, double tolerance) {
  if (t.degenerate) {  // a segment or a point: the distance to its edges
    for (int k = 0; k < 3; ++k)
      if (segment_distance(p, q, t.p[k], t.p[(k + 1) % 3]) <= tolerance) return true;
    return false;
  }
  return segment_meets_plane_triangle(p, q, plane_distance(p, t), plane_distance(q, t), t, tolerance);
}

/// Whether a's three edges miss b (not degenerate) by its plane alone: all of
/// a's corners beyond the tolerance on one side, where every edge's test
/// stops. `d` gets their plane distances for the edges' tests otherwise.
bool beside_plane(const Triangle& a, const Triangle& b, double tolerance, std::array<double, 3>& d) {
  for (std::size_t k = 0; k < 3; ++k) d[k] = plane_distance(a.p[k], b);
  return (d[0] > tolerance && d[1] > tolerance && d[2] > tolerance) ||
         (d[0] < -tolerance && d[1] < -tolerance && d[2] < -tolerance);
}

bool meet(const Triangle& a, const Triangle& b, double tolerance) {
  if (a.degenerate || b.degenerate) {
    for (int k = 0; k < 3; ++k)
      if (segment_meets_triangle(a.p[k], a.p[(k + 1) % 3], b, tolerance) ||
          segment_meets_triangle(b.p[k], b.p[(k + 1) % 3], a, tolerance))
        return true;
    return false;
  }
  // Each corner's distance to the other plane once, not once per edge.
  std::array<double, 3> da{}, db{};
  const bool a_beside = beside_plane(a, b, tolerance, da), b_beside = beside_plane(b, a, tolerance, db);
  if (a_beside && b_beside) return false;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t l = (k + 1) % 3;
    if ((!a_beside && segment_meets_plane_triangle(a.p[k], a.p[l], da[k], da[l], b, tolerance)) ||
        (!b_beside && segment_meets_plane_triangle(b.p[k], b.p[l], db[k], db[l], a, tolerance)))
      return true;
  }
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
  // Sweep and prune along x: the pairs whose boxes overlap are tested as the
  // sweep finds them, each face's run of later faces on one thread (a blown
  // up cage animation has a million such pairs a frame: no list of them).
  std::vector<Index> order(static_cast<std::size_t>(nf));
  std::iota(order.begin(), order.end(), Index{0});
  std::sort(order.begin(), order.end(), [&](Index i, Index j) { return lo(i, 0) < lo(j, 0) || (lo(i, 0) == lo(j, 0) && i < j); });
  std::vector<std::vector<std::array<Index, 2>>> found(order.size());
  internal::parallel_for_dynamic(static_cast<std::ptrdiff_t>(order.size()), 16, [&](std::ptrdiff_t s) {
    const Index f = order[static_cast<std::size_t>(s)];
    if (tri[static_cast<std::size_t>(f)].degenerate) return;
    for (std::size_t u = static_cast<std::size_t>(s) + 1; u < order.size() && lo(order[u], 0) <= hi(f, 0); ++u) {
      const Index g = order[u];
      if (tri[static_cast<std::size_t>(g)].degenerate) continue;
      if (lo(g, 1) > hi(f, 1) || lo(f, 1) > hi(g, 1) || lo(g, 2) > hi(f, 2) || lo(f, 2) > hi(g, 2)) continue;
      const Index a = std::min(f, g), b = std::max(f, g);
      if (faces_intersect(F, a, b, tri[static_cast<std::size_t>(a)], tri[static_cast<std::size_t>(b)], tol))
        found[static_cast<std::size_t>(s)].push_back({a, b});
    }
  });
  std::vector<std::array<Index, 2>> pairs;
  for (const auto& run : found) pairs.insert(pairs.end(), run.begin(), run.end());
  std::sort(pairs.begin(), pairs.end());
  r.pairs.resize(static_cast<Index>(pairs.size()), 2);
  for (std::size_t k = 0; k < pairs.size(); ++k)
    r.pairs.row(static_cast<Index>(k)) << static_cast<int>(pairs[k][0]), static_cast<int>(pairs[k][1]);
  return r;
}

}  // namespace cager
