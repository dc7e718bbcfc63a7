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
#if defined(__AVX__)
#include <immintrin.h>
#endif
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

// The face blocks pass GCC/clang vectors (VecD, VecL) between functions of
// this file only, so the ABI change the compilers note for them without AVX
// is moot.
#if defined(__clang__)
#if __has_warning("-Wpsabi")
#pragma clang diagnostic ignored "-Wpsabi"
#endif
#elif defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace cager {

namespace {

struct GridFace {
  double ax, ay, az, bx, by, bz, cx, cy, cz;
  double ymin, ymax, zmin, zmax, xmax;
};

// Four faces at a time: GCC/clang vectors, whose compares give lane masks
// (-1 or 0) and whose arithmetic is the scalar one lane by lane.
constexpr int kLanes = 4;
using VecD = double __attribute__((vector_size(sizeof(double) * kLanes)));
using VecL = long long __attribute__((vector_size(sizeof(long long) * kLanes)));

bool any(VecL m) {
#if defined(__AVX__)
  return _mm256_testz_si256(reinterpret_cast<__m256i>(m), reinterpret_cast<__m256i>(m)) == 0;  // one vptest
#else
  return (m[0] | m[1] | m[2] | m[3]) != 0;
#endif
}
VecD abs4(VecD v) { return v < 0 ? -v : v; }
VecD max4(VecD a, VecD b) { return a > b ? a : b; }
VecD broadcast(double v) { return VecD{v, v, v, v}; }

/// Up to four faces of one cell, lane by lane; a lane without a face has an
/// empty box (min +inf, max -inf), which no point is in.
struct FaceBlock {
  VecD ax, ay, az, bx, by, bz, cx, cy, cz;
  VecD ymin, ymax, zmin, zmax, xmax;
};

FaceBlock empty_block() {
  const double inf = std::numeric_limits<double>::infinity();
  FaceBlock b{};
  b.ymin = b.zmin = broadcast(inf);
  b.ymax = b.zmax = b.xmax = broadcast(-inf);
  return b;
}

void set_lane(FaceBlock& b, int l, const GridFace& g) {
  b.ax[l] = g.ax, b.ay[l] = g.ay, b.az[l] = g.az;
  b.bx[l] = g.bx, b.by[l] = g.by, b.bz[l] = g.bz;
  b.cx[l] = g.cx, b.cy[l] = g.cy, b.cz[l] = g.cz;
  b.ymin[l] = g.ymin, b.ymax[l] = g.ymax, b.zmin[l] = g.zmin, b.zmax[l] = g.zmax, b.xmax[l] = g.xmax;
}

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
    // The faces by decreasing largest x (a face with a NaN corner first), so
    // that each cell's faces come in that order too: a point's scan stops at
    // the first block whose faces all lie behind it.
    const auto x_key = [](const GridFace& g) {
      return std::isnan(g.xmax) ? std::numeric_limits<double>::infinity() : g.xmax;
    };
    std::stable_sort(faces.begin(), faces.end(),
                     [&](const GridFace& a, const GridFace& b) { return x_key(a) > x_key(b); });
    // Counting sort of (cell, face) into blocks of four faces per cell.
    const std::size_t cells = static_cast<std::size_t>(n_ * n_);
    std::vector<Index> count(cells, 0);
    auto for_cells = [&](const GridFace& g, auto&& body) {
      const Index i0 = cell(g.ymin, y0_, inv_y_), i1 = cell(g.ymax, y0_, inv_y_);
      const Index j0 = cell(g.zmin, z0_, inv_z_), j1 = cell(g.zmax, z0_, inv_z_);
      for (Index i = i0; i <= i1; ++i)
        for (Index j = j0; j <= j1; ++j) body(static_cast<std::size_t>(i * n_ + j));
    };
    for (const GridFace& g : faces) for_cells(g, [&](std::size_t c) { ++count[c]; });
    start_.assign(cells + 1, 0);
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] = start_[c] + (count[c] + kLanes - 1) / kLanes;
    blocks_.assign(static_cast<std::size_t>(start_.back()), empty_block());
    std::fill(count.begin(), count.end(), 0);  // now the faces placed in each cell
    for (const GridFace& g : faces)
      for_cells(g, [&](std::size_t c) {
        const Index k = count[c]++;
        set_lane(blocks_[static_cast<std::size_t>(start_[c] + k / kLanes)], static_cast<int>(k % kLanes), g);
      });
  }

  /// The cells, and the cell of a point's projection (-1 when it is outside
  /// every face's box, or not a number).
  Index cells() const { return n_ * n_; }
  Index cell_of(double py, double pz) const {
    if (blocks_.empty() || !(py >= y0_ && py <= y1_ && pz >= z0_ && pz <= z1_)) return -1;
    return cell(py, y0_, inv_y_) * n_ + cell(pz, z0_, inv_z_);
  }

  /// The winding number of p by crossings, or NaN when it is not certified
  /// (whatever the order of the faces: NaN if any face of the cell asks for
  /// it, the signed count otherwise).
  double winding(double px, double py, double pz) const {
    if (std::isnan(px) || std::isnan(py) || std::isnan(pz)) return std::numeric_limits<double>::quiet_NaN();
    const Index ci = cell_of(py, pz);
    if (ci < 0) return 0.0;
    const std::size_t c = static_cast<std::size_t>(ci);
    const VecD vx = broadcast(px), vy = broadcast(py), vz = broadcast(pz);
    const VecD filter = broadcast(1e-12), near = broadcast(1e-9), zero = broadcast(0.0);
    int w = 0;
    for (Index k = start_[c]; k < start_[c + 1]; ++k) {
      const FaceBlock& b = blocks_[static_cast<std::size_t>(k)];
      if (b.xmax[0] < px) break;  // this block's faces and the next ones are all behind p
      const VecL in = ~((vy < b.ymin) | (vy > b.ymax) | (vz < b.zmin) | (vz > b.zmax) | (b.xmax < vx));
      if (!any(in)) continue;
      const VecD ay = b.ay - vy, az = b.az - vz, by = b.by - vy, bz = b.bz - vz;
      const VecD cy = b.cy - vy, cz = b.cz - vz;
      const VecD e_ab = ay * bz - az * by, e_bc = by * cz - bz * cy, e_ca = cy * az - cz * ay;
      const VecL grazes = (abs4(e_ab) <= filter * (abs4(ay * bz) + abs4(az * by))) |
                          (abs4(e_bc) <= filter * (abs4(by * cz) + abs4(bz * cy))) |
                          (abs4(e_ca) <= filter * (abs4(cy * az) + abs4(cz * ay)));
      if (any(in & grazes)) return std::numeric_limits<double>::quiet_NaN();  // the ray grazes an edge or a vertex
      const VecL positive = e_ab > zero;
      const VecL hit = in & ((e_bc > zero) == positive) & ((e_ca > zero) == positive);
      if (!any(hit)) continue;  // misses the four faces
      const VecD ax = b.ax - vx, bx = b.bx - vx, cx = b.cx - vx;
      const VecD x = (e_bc * ax + e_ca * bx + e_ab * cx) / (e_ab + e_bc + e_ca);
      if (any(hit & (abs4(x) <= near * max4(max4(abs4(ax), abs4(bx)), abs4(cx)))))
        return std::numeric_limits<double>::quiet_NaN();  // on or next to a face
      const VecL ahead = hit & (x > zero);
      for (int l = 0; l < kLanes; ++l)
        if (ahead[l]) w += positive[l] ? 1 : -1;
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
  std::vector<Index> start_;      // cell c's blocks are [start_[c], start_[c + 1])
  std::vector<FaceBlock> blocks_;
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
  // The points in the order of their cells, so that one cell's faces stay
  // in the caches for all its points (in a tangle a cell holds most of the
  // faces, and visiting the cells in the points' own order streamed them
  // from memory once per point). Each point's value does not depend on it.
  std::vector<Index> start(static_cast<std::size_t>(grid.cells() + 2), 0), order(static_cast<std::size_t>(P.rows()));
  std::vector<Index> cell(static_cast<std::size_t>(P.rows()));
  for (Index i = 0; i < P.rows(); ++i) {
    cell[static_cast<std::size_t>(i)] = grid.cell_of(P(i, 1), P(i, 2)) + 1;  // 0: no cell
    ++start[static_cast<std::size_t>(cell[static_cast<std::size_t>(i)] + 1)];
  }
  for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  for (Index i = 0; i < P.rows(); ++i) order[static_cast<std::size_t>(start[static_cast<std::size_t>(cell[static_cast<std::size_t>(i)])]++)] = i;
  std::vector<char> was_exact(static_cast<std::size_t>(P.rows()), 0);
  // Dynamic chunks: the cells' costs differ (a tangle's crowded cells).
  internal::parallel_for_dynamic(P.rows(), 256, [&](std::ptrdiff_t k) {
    const Index i = order[static_cast<std::size_t>(k)];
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
