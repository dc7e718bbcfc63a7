// Per-frame cage validity: winding numbers (fast_winding.hpp), folds and
// self-intersections (self_intersection.hpp), and the point errors. Every
// frame is independent, so frames run in parallel and each frame's own work
// is serial: the result is the same whatever the thread count.

#include <cager/errors.hpp>
#include <cager/measures/fast_winding.hpp>
#include <cager/measures/validity.hpp>
#include <cager/mesh.hpp>

#include "internal/parallel.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace cager {

namespace {

// The aggregates over frames of the per-frame counts.
void summarise(ValidityResult& r) {
  const Index T = r.outside.size();
  r.frames_invalid = 0;
  if (T == 0) return;
  r.outside_max = r.outside.maxCoeff();
  r.folded_max = r.folded.maxCoeff();
  r.self_intersections_max = r.self_intersections.maxCoeff();
  r.outside_mean = r.outside.cast<double>().mean();
  r.folded_mean = r.folded.cast<double>().mean();
  r.self_intersections_mean = r.self_intersections.cast<double>().mean();
  r.local_intersections_max = r.local_intersections.maxCoeff();
  r.distant_intersections_max = (r.self_intersections - r.local_intersections).maxCoeff();
  r.winding_min_all = r.winding_min.minCoeff();
  r.winding_max_all = r.winding_max.maxCoeff();
  for (Index t = 0; t < T; ++t)
    if (r.outside(t) > 0 || r.folded(t) > 0 || r.self_intersections(t) > 0) ++r.frames_invalid;
}

/// For every face, the faces at most `rings` face rings from it (sharing a
/// vertex is one ring), sorted: breadth first over the faces around the
/// vertices, ring by ring. Each face alone, so faces run in parallel.
std::vector<std::vector<int>> faces_within_rings(IndexMatrixCRef CF, Index vertices, int rings) {
  const Index F = CF.rows();
  std::vector<std::vector<int>> around(static_cast<std::size_t>(vertices));
  for (Index f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) around[static_cast<std::size_t>(CF(f, k))].push_back(static_cast<int>(f));
  std::vector<std::vector<int>> near(static_cast<std::size_t>(F));
  internal::parallel_for(F, [&](std::ptrdiff_t f) {
    std::vector<int>& seen = near[static_cast<std::size_t>(f)];
    seen.push_back(static_cast<int>(f));
    std::size_t ring_start = 0;
    for (int ring = 0; ring < rings; ++ring) {
      const std::size_t ring_end = seen.size();
      for (std::size_t i = ring_start; i < ring_end; ++i)
        for (int k = 0; k < 3; ++k)
          for (int g : around[static_cast<std::size_t>(CF(seen[i], k))])
            if (std::find(seen.begin(), seen.end(), g) == seen.end()) seen.push_back(g);
      ring_start = ring_end;
    }
    std::sort(seen.begin(), seen.end());
  });
  return near;
}

ValidityResult validity(MatrixCRef cages, IndexMatrixCRef CF, MatrixCRef Q, const MatrixCRef* X,
                        const ValidityOptions& o) {
  if (cages.cols() % 3 != 0 || Q.cols() != cages.cols())
    throw InvalidInputError("cage_validity: cages (#V by 3T) and points (#P by 3T) must have the same frames");
  if (X && (X->rows() != Q.rows() || X->cols() != Q.cols()))
    throw InvalidInputError("cage_validity: the reference frames must be #P by 3T like the points");
  if (CF.cols() != 3 || (CF.size() > 0 && (CF.minCoeff() < 0 || CF.maxCoeff() >= cages.rows())))
    throw InvalidInputError("cage_validity: the faces must be #F by 3 with indices in [0, " +
                            std::to_string(cages.rows()) + ")");
  const Index T = cages.cols() / 3;
  ValidityResult r;
  for (auto* v : {&r.outside, &r.folded, &r.covered_twice, &r.inverted, &r.self_intersections,
                  &r.local_intersections, &r.degenerate_faces, &r.exact_evaluations})
    v->setZero(T);
  const std::vector<std::vector<int>> near =
      o.self_intersections && o.local_rings > 0 ? faces_within_rings(CF, cages.rows(), o.local_rings)
                                                : std::vector<std::vector<int>>();
  r.winding_min.setZero(T);
  r.winding_max.setZero(T);
  if (X) r.error_max.setZero(T);
  Eigen::VectorXi worst_point = Eigen::VectorXi::Constant(T, -1);

  auto frame = [&](std::ptrdiff_t t) {
    const auto C = cages.middleCols(3 * t, 3);
    const auto P = Q.middleCols(3 * t, 3);
    const FastWindingResult w = fast_winding_numbers(C, CF, P);
    int outside = 0, twice = 0, inverted = 0;
    for (Index i = 0; i < w.winding.size(); ++i) {
      const double wi = w.winding(i);
      outside += !(wi > o.outside);
      twice += wi >= o.covered_twice;
      inverted += wi <= o.inverted;
    }
    r.outside(t) = outside;
    r.covered_twice(t) = twice;
    r.inverted(t) = inverted;
    r.folded(t) = twice + inverted;
    r.exact_evaluations(t) = static_cast<int>(w.exact_evaluations);
    if (w.winding.size() > 0) r.winding_min(t) = w.winding.minCoeff(), r.winding_max(t) = w.winding.maxCoeff();
    if (o.self_intersections) {
      const SelfIntersectionResult s = self_intersections(C, CF, o.intersection);
      r.self_intersections(t) = static_cast<int>(s.pairs.rows());
      int local = 0;
      if (!near.empty())
        for (Index p = 0; p < s.pairs.rows(); ++p) {
          const std::vector<int>& n = near[static_cast<std::size_t>(s.pairs(p, 0))];
          local += std::binary_search(n.begin(), n.end(), s.pairs(p, 1));
        }
      r.local_intersections(t) = local;
      r.degenerate_faces(t) = static_cast<int>(s.degenerate_faces);
    }
    if (X && Q.rows() > 0) {
      Index k = 0;
      r.error_max(t) = (P - X->middleCols(3 * t, 3)).rowwise().norm().maxCoeff(&k);
      worst_point(t) = static_cast<int>(k);
    }
  };
  if (T == 1)
    frame(0);
  else
    internal::parallel_for_dynamic(T, 1, frame);

  if (T == 0) return r;
  summarise(r);
  if (X && Q.rows() > 0) {
    Index t = 0;
    r.worst_error = r.error_max.maxCoeff(&t);  // the first frame of the largest error
    r.worst_error_frame = t;
    r.worst_error_point = worst_point(t);
    const double diagonal = bounding_box_diagonal(X->leftCols(3));
    r.worst_error_fraction = diagonal > 0 ? r.worst_error / diagonal : 0.0;
  }
  return r;
}

}  // namespace

ValidityResult cage_validity(MatrixCRef cages, IndexMatrixCRef CF, MatrixCRef Q, const ValidityOptions& options) {
  return validity(cages, CF, Q, nullptr, options);
}

ValidityResult cage_validity(MatrixCRef cages, IndexMatrixCRef CF, MatrixCRef Q, MatrixCRef X,
                             const ValidityOptions& options) {
  return validity(cages, CF, Q, &X, options);
}

void append_validity(ValidityResult& r, const ValidityResult& next) {
  if (r.error_max.size() != 0 || next.error_max.size() != 0)
    throw InvalidInputError("append_validity: results with point errors cannot be appended");
  const auto append_i = [](Eigen::VectorXi& a, const Eigen::VectorXi& b) {
    Eigen::VectorXi c(a.size() + b.size());
    c << a, b;
    a = std::move(c);
  };
  const auto append_d = [](Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    Eigen::VectorXd c(a.size() + b.size());
    c << a, b;
    a = std::move(c);
  };
  for (auto [a, b] : {std::pair{&r.outside, &next.outside}, std::pair{&r.folded, &next.folded},
                      std::pair{&r.covered_twice, &next.covered_twice}, std::pair{&r.inverted, &next.inverted},
                      std::pair{&r.self_intersections, &next.self_intersections},
                      std::pair{&r.local_intersections, &next.local_intersections},
                      std::pair{&r.degenerate_faces, &next.degenerate_faces},
                      std::pair{&r.exact_evaluations, &next.exact_evaluations}})
    append_i(*a, *b);
  append_d(r.winding_min, next.winding_min);
  append_d(r.winding_max, next.winding_max);
  summarise(r);
}

}  // namespace cager
