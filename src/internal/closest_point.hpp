#pragma once
// The closest point of a cage to a point, as its face and barycentric
// coordinates: the harmonic coordinates' hat functions at grid nodes and far
// points, and the frames' enclosure constraints (never installed).

#include <cager/types.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <vector>

namespace cager::internal {

/// Barycentric coordinates (of a, b, c) of the point of triangle (a, b, c)
/// closest to p. Ericson, "Real-Time Collision Detection" (2005), section 5.1.5.
inline Eigen::Vector3d closest_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                           const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  // The closest point is on an edge when the barycentric coordinate of the
  // opposite vertex is <= 0 and the projection falls between the edge's
  // ends; the fraction along the edge is then near / (near - far).
  double t = 0;
  auto on_edge = [&t](double opposite, double near, double far) {
    if (!(opposite <= 0 && near >= 0 && far <= 0)) return false;
    t = near / (near - far);
    return true;
  };
  const double vc = d1 * d4 - d3 * d2;
  if (on_edge(vc, d1, d3)) return {1 - t, t, 0};
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (on_edge(vb, d2, d6)) return {1 - t, 0, t};
  const double va = d3 * d6 - d5 * d4;
  if (on_edge(va, d4 - d3, d6 - d5)) return {0, 1 - t, t};
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

/// The closest cage point: its face and that face's 3 (vertex, weight) pairs.
struct ClosestCagePoint {
  Index face = -1;
  std::array<int, 3> vertex{};
  std::array<double, 3> weight{};
};

/// Closest points of the cage (C, CF), which must outlive it; faces whose
/// bounding sphere is farther than the best so far are skipped. Ties go to
/// the lowest face.
class ClosestPoint {
 public:
  ClosestPoint(MatrixCRef C, IndexMatrixCRef CF) : C_(C), CF_(CF) {
    centre_.resize(static_cast<std::size_t>(CF.rows()));
    radius_.resize(static_cast<std::size_t>(CF.rows()));
    for (Index f = 0; f < CF.rows(); ++f) {
      const Eigen::Vector3d a = C.row(CF(f, 0)), b = C.row(CF(f, 1)), c = C.row(CF(f, 2));
      const Eigen::Vector3d centre = (a + b + c) / 3.0;
      centre_[static_cast<std::size_t>(f)] = centre;
      radius_[static_cast<std::size_t>(f)] =
          std::max({(a - centre).norm(), (b - centre).norm(), (c - centre).norm()});
    }
  }

  ClosestCagePoint of(const Eigen::Vector3d& p) const {
    double best = std::numeric_limits<double>::infinity();
    ClosestCagePoint result;
    for (Index f = 0; f < CF_.rows(); ++f) {
      // A face whose bounding sphere is farther than the best cannot win.
      const double lower =
          (p - centre_[static_cast<std::size_t>(f)]).norm() - radius_[static_cast<std::size_t>(f)];
      if (lower > 0 && lower * lower >= best) continue;
      const Eigen::Vector3d a = C_.row(CF_(f, 0)), b = C_.row(CF_(f, 1)), c = C_.row(CF_(f, 2));
      const Eigen::Vector3d w = closest_barycentric(p, a, b, c);
      const double d2 = (w[0] * a + w[1] * b + w[2] * c - p).squaredNorm();
      if (d2 < best) {
        best = d2;
        result.face = f;
        for (int l = 0; l < 3; ++l) {
          result.vertex[l] = CF_(f, l);
          result.weight[l] = w[l];
        }
      }
    }
    return result;
  }

 private:
  MatrixCRef C_;
  IndexMatrixCRef CF_;
  std::vector<Eigen::Vector3d> centre_;
  std::vector<double> radius_;
};

}  // namespace cager::internal
