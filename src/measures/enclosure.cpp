// Generalized winding numbers (Jacobson et al. 2013) by the solid-angle
// formula of van Oosterom and Strackee (1983). For a triangle (A, B, C) seen
// from p, with a = A - p, b = B - p, c = C - p:
//
//   tan(Omega / 2) = a . (b x c) / (|a||b||c| + (a.b)|c| + (b.c)|a| + (c.a)|b|)
//
// and atan2 of numerator and denominator gives Omega in (-2 pi, 2 pi] with the
// right branch, so no case analysis is needed, except on a face itself, where
// Omega jumps from -2 pi to 2 pi: a point on a face counts 0 for that face, so
// a point on the surface collects half the sphere, w = 1/2. The faces are gathered once into
// structure-of-arrays form so that the inner loop streams contiguous memory.

#include <cager/errors.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/mesh.hpp>

#include "internal/parallel.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace cager {

namespace {

struct Faces {
  std::vector<double> ax, ay, az, bx, by, bz, cx, cy, cz;
  std::size_t size() const { return ax.size(); }
};

Faces gather_faces(MatrixCRef C, IndexMatrixCRef CF, const char* what) {
  if (C.cols() != 3 || CF.cols() != 3)
    throw InvalidInputError(std::string(what) + ": the cage must be #V by 3 and its faces #F by 3");
  if (CF.size() > 0 && (CF.minCoeff() < 0 || CF.maxCoeff() >= C.rows()))
    throw InvalidInputError(std::string(what) + ": a face index is out of range [0, " +
                            std::to_string(C.rows()) + ")");
  Faces f;
  const auto n = static_cast<std::size_t>(CF.rows());
  for (auto* v : {&f.ax, &f.ay, &f.az, &f.bx, &f.by, &f.bz, &f.cx, &f.cy, &f.cz}) v->resize(n);
  for (Index i = 0; i < CF.rows(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    f.ax[k] = C(CF(i, 0), 0), f.ay[k] = C(CF(i, 0), 1), f.az[k] = C(CF(i, 0), 2);
    f.bx[k] = C(CF(i, 1), 0), f.by[k] = C(CF(i, 1), 1), f.bz[k] = C(CF(i, 1), 2);
    f.cx[k] = C(CF(i, 2), 0), f.cy[k] = C(CF(i, 2), 1), f.cz[k] = C(CF(i, 2), 2);
  }
  return f;
}

double winding_number(const Faces& f, double px, double py, double pz) {
  double sum = 0.0;
  const std::size_t n = f.size();
  for (std::size_t k = 0; k < n; ++k) {
    const double ax = f.ax[k] - px, ay = f.ay[k] - py, az = f.az[k] - pz;
    const double bx = f.bx[k] - px, by = f.by[k] - py, bz = f.bz[k] - pz;
    const double cx = f.cx[k] - px, cy = f.cy[k] - py, cz = f.cz[k] - pz;
    const double la = std::sqrt(ax * ax + ay * ay + az * az);
    const double lb = std::sqrt(bx * bx + by * by + bz * bz);
    const double lc = std::sqrt(cx * cx + cy * cy + cz * cz);
    const double det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
    const double den = la * lb * lc + (ax * bx + ay * by + az * bz) * lc +
                       (bx * cx + by * cy + bz * cz) * la + (cx * ax + cy * ay + cz * az) * lb;
    // On the face's plane (|det| at rounding level) the solid angle is 0
    // outside the triangle and +-2 pi, by the sign of a rounding error,
    // inside it: take their mean, 0, so that a point on the surface gets 1/2.
    if (std::abs(det) > 1e-12 * la * lb * lc) sum += std::atan2(det, den);
  }
  return sum / (2.0 * std::numbers::pi);  // sum of Omega / 2, over 4 pi / 2
}

// Squared distance from p to triangle (a, b, c): Ericson, Real-Time Collision
// Detection, 5.1.5 (closest point by Voronoi regions).
double squared_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - (d1 / (d1 - d3)) * ab).squaredNorm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - (d2 / (d2 - d6)) * ac).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (bp - ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)).squaredNorm();
  const double denom = 1.0 / (va + vb + vc);
  return (ap - (vb * denom) * ab - (vc * denom) * ac).squaredNorm();
}

double point_distance(MatrixCRef C, IndexMatrixCRef CF, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (Index f = 0; f < CF.rows(); ++f)
    best = std::min(best, squared_distance(p, C.row(CF(f, 0)), C.row(CF(f, 1)), C.row(CF(f, 2))));
  return std::sqrt(best);
}

void check_points(MatrixCRef P, const char* what) {
  if (P.cols() != 3) throw InvalidInputError(std::string(what) + ": the points must be #P by 3");
}

}  // namespace

Eigen::VectorXd winding_numbers(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) {
  check_points(P, "winding_numbers");
  const Faces faces = gather_faces(C, CF, "winding_numbers");
  Eigen::VectorXd w(P.rows());
  internal::parallel_for(P.rows(), [&](std::ptrdiff_t i) {
    w(i) = winding_number(faces, P(i, 0), P(i, 1), P(i, 2));
  });
  return w;
}

Eigen::VectorXd distance_to_surface(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) {
  check_points(P, "distance_to_surface");
  gather_faces(C, CF, "distance_to_surface");  // checks the indices
  Eigen::VectorXd d(P.rows());
  internal::parallel_for(P.rows(), [&](std::ptrdiff_t i) {
    d(i) = point_distance(C, CF, P.row(i).transpose());
  });
  return d;
}

EnclosureResult enclosure(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P, const EnclosureOptions& options) {
  EnclosureResult r;
  r.winding = winding_numbers(C, CF, P);
  r.diagonal = bounding_box_diagonal(P);
  std::vector<Index> out;
  for (Index i = 0; i < P.rows(); ++i)
    if (!(r.winding(i) > options.threshold)) out.push_back(i);
  r.outside = static_cast<Index>(out.size());
  if (out.empty() || !options.distances) return r;
  Eigen::VectorXd d(r.outside);
  internal::parallel_for(r.outside, [&](std::ptrdiff_t k) {
    d(k) = point_distance(C, CF, P.row(out[static_cast<std::size_t>(k)]).transpose());
  });
  Index k = 0;
  r.worst_distance = d.maxCoeff(&k);
  r.worst_point = out[static_cast<std::size_t>(k)];
  r.worst_distance_fraction = r.diagonal > 0 ? r.worst_distance / r.diagonal : 0.0;
  return r;
}

SequenceEnclosure enclosure_sequence(MatrixCRef cages, IndexMatrixCRef CF, MatrixCRef X,
                                     const EnclosureOptions& options) {
  if (cages.cols() % 3 != 0 || X.cols() != cages.cols())
    throw InvalidInputError("enclosure_sequence: cages (#V by 3T) and points (#P by 3T) must have the same frames");
  const Index T = X.cols() / 3;
  SequenceEnclosure r;
  r.outside.resize(T);
  r.worst_distance_fraction.resize(T);
  for (Index t = 0; t < T; ++t) {
    const EnclosureResult e = enclosure(cages.middleCols(3 * t, 3), CF, X.middleCols(3 * t, 3), options);
    r.outside(t) = static_cast<int>(e.outside);
    r.worst_distance_fraction(t) = e.worst_distance_fraction;
    if (e.outside > 0) ++r.frames_not_enclosing;
  }
  return r;
}

}  // namespace cager
