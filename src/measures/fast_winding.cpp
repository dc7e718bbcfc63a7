// Winding numbers by signed ray crossings (+x), certified or evaluated
// exactly; the argument is in the header.
//
// Crossing of the ray p + s e_x (s > 0) with the face (A, B, C): with
// a = A - p etc., the 2D determinants e_ab = a_y b_z - a_z b_y, e_bc, e_ca are
// the doubled signed areas of the triangles (p, A, B), (p, B, C), (p, C, A) in
// the (y, z) plane; p's projection is inside the projected face iff all three
// have one sign, and their sum is n_x = ((B - A) x (C - A))_x. The crossing's
// barycentric weights are e_bc, e_ca, e_ab over that sum, so its abscissa is
// (e_bc a_x + e_ca b_x + e_ab c_x) / n_x, and it counts sign(n_x) when it is
// ahead of p.
//
// The grid's cell of a coordinate is floor((v - v0) / h) clamped: monotone in
// v in floating point, so a face registered in the cells of its closed box is
// found from every point inside that box.

#include <cager/errors.hpp>
#include <cager/measures/fast_winding.hpp>

#include "internal/parallel.hpp"
#include "internal/solid_angle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace cager {

namespace {

struct GridFace {
  double ax, ay, az, bx, by, bz, cx, cy, cz;
  double ymin, ymax, zmin, zmax, xmax;
};

class CrossingGrid {
 public:
  CrossingGrid(MatrixCRef C, IndexMatrixCRef CF) {
    const Index nf = CF.rows();
    if (nf == 0) return;
    std::vector<GridFace> faces(static_cast<std::size_t>(nf));
    y0_ = z0_ = std::numeric_limits<double>::infinity();
    double y1 = -y0_, z1 = -z0_;
    for (Index f = 0; f < nf; ++f) {
      GridFace& g = faces[static_cast<std::size_t>(f)];
      const auto A = C.row(CF(f, 0)), B = C.row(CF(f, 1)), Cc = C.row(CF(f, 2));
      g = {A(0), A(1), A(2), B(0), B(1), B(2), Cc(0), Cc(1), Cc(2),
           std::min({A(1), B(1), Cc(1)}), std::max({A(1), B(1), Cc(1)}),
           std::min({A(2), B(2), Cc(2)}), std::max({A(2), B(2), Cc(2)}),
           std::max({A(0), B(0), Cc(0)})};
      y0_ = std::min(y0_, g.ymin), y1 = std::max(y1, g.ymax);
      z0_ = std::min(z0_, g.zmin), z1 = std::max(z1, g.zmax);
    }
    y1_ = y1, z1_ = z1;
    n_ = std::max<Index>(1, static_cast<Index>(std::ceil(std::sqrt(static_cast<double>(nf)))));
    inv_y_ = y1 > y0_ ? static_cast<double>(n_) / (y1 - y0_) : 0.0;
    inv_z_ = z1 > z0_ ? static_cast<double>(n_) / (z1 - z0_) : 0.0;
    // Counting sort of (cell, face) into one array of face copies per cell.
    std::vector<Index> count(static_cast<std::size_t>(n_ * n_ + 1), 0);
    auto for_cells = [&](const GridFace& g, auto&& body) {
      const Index i0 = cell(g.ymin, y0_, inv_y_), i1 = cell(g.ymax, y0_, inv_y_);
      const Index j0 = cell(g.zmin, z0_, inv_z_), j1 = cell(g.zmax, z0_, inv_z_);
      for (Index i = i0; i <= i1; ++i)
        for (Index j = j0; j <= j1; ++j) body(i * n_ + j);
    };
    for (const GridFace& g : faces) for_cells(g, [&](Index c) { ++count[static_cast<std::size_t>(c + 1)]; });
    for (std::size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
    start_ = count;
    cells_.resize(static_cast<std::size_t>(count.back()));
    for (const GridFace& g : faces)
      for_cells(g, [&](Index c) { cells_[static_cast<std::size_t>(count[static_cast<std::size_t>(c)]++)] = g; });
  }

  /// The winding number of p by crossings, or NaN when it is not certified.
  double winding(double px, double py, double pz) const {
    if (std::isnan(px) || std::isnan(py) || std::isnan(pz)) return std::numeric_limits<double>::quiet_NaN();
    if (cells_.empty() || py < y0_ || py > y1_ || pz < z0_ || pz > z1_) return 0.0;
    const Index c = cell(py, y0_, inv_y_) * n_ + cell(pz, z0_, inv_z_);
    int w = 0;
    for (Index k = start_[static_cast<std::size_t>(c)]; k < start_[static_cast<std::size_t>(c + 1)]; ++k) {
      const GridFace& g = cells_[static_cast<std::size_t>(k)];
      if (py < g.ymin || py > g.ymax || pz < g.zmin || pz > g.zmax || g.xmax < px) continue;
      const double ay = g.ay - py, az = g.az - pz, by = g.by - py, bz = g.bz - pz;
      const double cy = g.cy - py, cz = g.cz - pz;
      const double e_ab = ay * bz - az * by, e_bc = by * cz - bz * cy, e_ca = cy * az - cz * ay;
      constexpr double kFilter = 1e-12;
      if (std::abs(e_ab) <= kFilter * (std::abs(ay * bz) + std::abs(az * by)) ||
          std::abs(e_bc) <= kFilter * (std::abs(by * cz) + std::abs(bz * cy)) ||
          std::abs(e_ca) <= kFilter * (std::abs(cy * az) + std::abs(cz * ay)))
        return std::numeric_limits<double>::quiet_NaN();  // the ray grazes an edge or a vertex
      const bool positive = e_ab > 0;
      if ((e_bc > 0) != positive || (e_ca > 0) != positive) continue;  // misses the face
      const double ax = g.ax - px, bx = g.bx - px, cx = g.cx - px;
      const double x = (e_bc * ax + e_ca * bx + e_ab * cx) / (e_ab + e_bc + e_ca);
      if (std::abs(x) <= 1e-9 * std::max({std::abs(ax), std::abs(bx), std::abs(cx)}))
        return std::numeric_limits<double>::quiet_NaN();  // on or next to the face
      if (x > 0) w += positive ? 1 : -1;
    }
    return static_cast<double>(w);
  }

 private:
  Index cell(double v, double v0, double inv) const {
    const double s = std::floor((v - v0) * inv);
    return s <= 0 ? 0 : (s >= static_cast<double>(n_ - 1) ? n_ - 1 : static_cast<Index>(s));
  }

  double y0_ = 0, y1_ = 0, z0_ = 0, z1_ = 0, inv_y_ = 0, inv_z_ = 0;
  Index n_ = 1;
  std::vector<Index> start_;
  std::vector<GridFace> cells_;
};

}  // namespace

bool is_closed_oriented(IndexMatrixCRef CF) {
  std::vector<std::pair<int, int>> forward, backward;
  forward.reserve(static_cast<std::size_t>(3 * CF.rows()));
  backward.reserve(forward.capacity());
  for (Index f = 0; f < CF.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = CF(f, k), j = CF(f, (k + 1) % 3);
      forward.emplace_back(i, j);
      backward.emplace_back(j, i);
    }
  std::sort(forward.begin(), forward.end());
  std::sort(backward.begin(), backward.end());
  return forward == backward;
}

FastWindingResult fast_winding_numbers(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) {
  if (P.cols() != 3) throw InvalidInputError("fast_winding_numbers: the points must be #P by 3");
  const internal::SoaFaces exact = internal::gather_faces(C, CF, "fast_winding_numbers");
  FastWindingResult r;
  r.closed = is_closed_oriented(CF);
  r.winding.resize(P.rows());
  if (!r.closed) {
    internal::parallel_for(P.rows(), [&](std::ptrdiff_t i) {
      r.winding(i) = internal::exact_winding_number(exact, P(i, 0), P(i, 1), P(i, 2));
    });
    r.exact_evaluations = P.rows();
    return r;
  }
  const CrossingGrid grid(C, CF);
  std::vector<char> was_exact(static_cast<std::size_t>(P.rows()), 0);
  internal::parallel_for(P.rows(), [&](std::ptrdiff_t i) {
    const double w = grid.winding(P(i, 0), P(i, 1), P(i, 2));
    if (!std::isnan(w)) {
      r.winding(i) = w;
      return;
    }
    r.winding(i) = internal::exact_winding_number(exact, P(i, 0), P(i, 1), P(i, 2));
    was_exact[static_cast<std::size_t>(i)] = 1;
  });
  r.exact_evaluations = static_cast<Index>(std::count(was_exact.begin(), was_exact.end(), 1));
  return r;
}

}  // namespace cager
