#pragma once
// Exact generalized winding numbers, shared by the enclosure and validity
// measures (never installed). The solid angle of a triangle (A, B, C) seen
// from p, with a = A - p, b = B - p, c = C - p, by van Oosterom and
// Strackee (1983):
//
//   tan(Omega / 2) = a . (b x c) / (|a||b||c| + (a.b)|c| + (b.c)|a| + (c.a)|b|)
//
// and atan2 of numerator and denominator gives Omega in (-2 pi, 2 pi] with the
// right branch, so no case analysis is needed, except on a face itself, where
// Omega jumps from -2 pi to 2 pi: a point on a face counts 0 for that face, so
// a point on the surface collects half the sphere, w = 1/2. The faces are
// gathered once into structure-of-arrays form so that the inner loop streams
// contiguous memory.

#include <cager/errors.hpp>
#include <cager/types.hpp>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace cager::internal {

struct SoaFaces {
  std::vector<double> ax, ay, az, bx, by, bz, cx, cy, cz;
  std::size_t size() const { return ax.size(); }
};

/// Checks the shapes and indices of (C, CF) and gathers the face corners.
inline SoaFaces gather_faces(MatrixCRef C, IndexMatrixCRef CF, const char* what) {
  if (C.cols() != 3 || CF.cols() != 3)
    throw InvalidInputError(std::string(what) + ": the cage must be #V by 3 and its faces #F by 3");
  if (CF.size() > 0 && (CF.minCoeff() < 0 || CF.maxCoeff() >= C.rows()))
    throw InvalidInputError(std::string(what) + ": a face index is out of range [0, " +
                            std::to_string(C.rows()) + ")");
  SoaFaces f;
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

/// The exact generalized winding number of the point (px, py, pz).
inline double exact_winding_number(const SoaFaces& f, double px, double py, double pz) {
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

}  // namespace cager::internal
