#pragma once
// Helpers of the animation-transfer tests: a 1-to-4 midpoint subdivision of a
// mesh and a point-in-cage test, both built in code.

#include <cager/mesh.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <numbers>
#include <utility>

namespace cager::test {

/// A mesh subdivided 1-to-4 at its edge midpoints: the points of the mesh
/// (rows [0, n)) followed by one midpoint per edge (row n + e for edge e of
/// `edges`), each triangle split into its three corner triangles and the
/// middle one, with the original winding.
struct MidpointSubdivision {
  Mesh mesh;
  Eigen::MatrixXi edges;  ///< #E by 2 endpoints; midpoint e is row n + e
};

inline MidpointSubdivision midpoint_subdivision(const Mesh& m) {
  MidpointSubdivision s;
  s.edges = cager::edges(m.F);
  const Index n = m.V.rows(), E = s.edges.rows();
  s.mesh.V.resize(n + E, 3);
  s.mesh.V.topRows(n) = m.V;
  for (Index e = 0; e < E; ++e) s.mesh.V.row(n + e) = 0.5 * (m.V.row(s.edges(e, 0)) + m.V.row(s.edges(e, 1)));
  // edges() is sorted: find an edge's row by binary search.
  auto midpoint = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    Index lo = 0, hi = E;
    while (lo < hi) {
      const Index mid = (lo + hi) / 2;
      if (s.edges(mid, 0) < a || (s.edges(mid, 0) == a && s.edges(mid, 1) < b)) lo = mid + 1;
      else hi = mid;
    }
    return static_cast<int>(n + lo);
  };
  s.mesh.F.resize(4 * m.F.rows(), 3);
  for (Index t = 0; t < m.F.rows(); ++t) {
    const int a = m.F(t, 0), b = m.F(t, 1), c = m.F(t, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    s.mesh.F.row(4 * t + 0) << a, ab, ca;
    s.mesh.F.row(4 * t + 1) << ab, b, bc;
    s.mesh.F.row(4 * t + 2) << ca, bc, c;
    s.mesh.F.row(4 * t + 3) << ab, bc, ca;
  }
  return s;
}

/// Winding number of every point of P (#P by 3) with respect to the closed
/// cage (C, CF): the solid angles of its triangles (Van Oosterom and
/// Strackee 1983) over 4 pi; 1 inside an outward cage, 0 outside.
inline Eigen::VectorXd cage_winding_numbers(const Eigen::MatrixXd& C, const Eigen::MatrixXi& CF,
                                            const Eigen::MatrixXd& P) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(P.rows());
  for (Index i = 0; i < P.rows(); ++i) {
    double sum = 0.0;
    for (Index f = 0; f < CF.rows(); ++f) {
      const Eigen::Vector3d a = (C.row(CF(f, 0)) - P.row(i)).transpose();
      const Eigen::Vector3d b = (C.row(CF(f, 1)) - P.row(i)).transpose();
      const Eigen::Vector3d c = (C.row(CF(f, 2)) - P.row(i)).transpose();
      const double la = a.norm(), lb = b.norm(), lc = c.norm();
      const double num = a.dot(b.cross(c));
      const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
      sum += 2.0 * std::atan2(num, den);
    }
    w(i) = sum / (4.0 * std::numbers::pi);
  }
  return w;
}

}  // namespace cager::test
