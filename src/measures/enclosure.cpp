// Generalized winding numbers (Jacobson et al. 2013): the solid-angle sum is
// in internal/solid_angle.hpp, shared with the validity measures.

#include <cager/errors.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/measures/fast_winding.hpp>
#include <cager/mesh.hpp>

#include "internal/parallel.hpp"
#include "internal/solid_angle.hpp"
#include "internal/triangle_distance.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace cager {

namespace {

using internal::squared_distance_to_triangle;

double point_distance(MatrixCRef C, IndexMatrixCRef CF, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (Index f = 0; f < CF.rows(); ++f)
    best = std::min(best, squared_distance_to_triangle(p, C.row(CF(f, 0)), C.row(CF(f, 1)), C.row(CF(f, 2))));
  return std::sqrt(best);
}

void check_points(MatrixCRef P, const char* what) {
  if (P.cols() != 3) throw InvalidInputError(std::string(what) + ": the points must be #P by 3");
}

}  // namespace

Eigen::VectorXd winding_numbers(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) {
  check_points(P, "winding_numbers");
  const internal::SoaFaces faces = internal::gather_faces(C, CF, "winding_numbers");
  Eigen::VectorXd w(P.rows());
  internal::parallel_for(P.rows(), [&](std::ptrdiff_t i) {
    w(i) = internal::exact_winding_number(faces, P(i, 0), P(i, 1), P(i, 2));
  });
  return w;
}

Eigen::VectorXd distance_to_surface(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) {
  check_points(P, "distance_to_surface");
  internal::gather_faces(C, CF, "distance_to_surface");  // checks the indices
  Eigen::VectorXd d(P.rows());
  internal::parallel_for(P.rows(), [&](std::ptrdiff_t i) {
    d(i) = point_distance(C, CF, P.row(i).transpose());
  });
  return d;
}

EnclosureResult enclosure(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P, const EnclosureOptions& options) {
  EnclosureResult r;
  // The crossing count, exact where certified and the solid-angle sum
  // elsewhere: the same classification as winding_numbers at a fraction of
  // its cost (fast_winding.hpp).
  r.winding = fast_winding_numbers(C, CF, P).winding;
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
