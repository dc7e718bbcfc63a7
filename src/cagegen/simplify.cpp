// Enclosing quadric edge collapse (CGAL Surface_mesh_simplification, GPL).
//
// Garland-Heckbert quadrics choose where the merged vertex goes; the
// progressive-hull rule of Sander et al. (2000) restricts it to the outer side
// of every face plane around the collapsed edge, so the new faces lie outside
// the old surface and each collapse only adds volume: the result encloses the
// input of the simplification. A collapse is also refused when its new faces
// would cross any other face (a dynamic uniform grid finds the candidates),
// which keeps thin limbs and separate shells apart and the cage free of
// self-intersections.

#include "cagegen/cgal_steps.hpp"
#include "internal/triangle_distance.hpp"

#include <cager/errors.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Edge_profile.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

namespace cager::internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Segment = Kernel::Segment_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using VertexIndex = SurfaceMesh::Vertex_index;
using FaceIndex = SurfaceMesh::Face_index;
namespace SMS = CGAL::Surface_mesh_simplification;

Eigen::Vector3d to_eigen(const Point& p) { return {p.x(), p.y(), p.z()}; }

/// A triangle with the ids of its corners, for the shared-corner rules.
struct IdTriangle {
  std::array<std::uint32_t, 3> id;
  std::array<Point, 3> p;
};

/// Whether two triangles meet anywhere but in the corners and edge they share.
/// The rules for shared corners are those of PMP::does_self_intersect.
bool triangles_meet(const IdTriangle& s, const IdTriangle& t) {
  int shared = 0;
  int si = -1, ti = -1;  // a shared corner in s and in t
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (s.id[i] == t.id[j]) {
        ++shared;
        si = i;
        ti = j;
      }
  if (shared == 0)
    return CGAL::do_intersect(Triangle(s.p[0], s.p[1], s.p[2]), Triangle(t.p[0], t.p[1], t.p[2]));
  if (shared == 1) {
    // Two triangles with one common corner meet elsewhere iff the edge of one
    // opposite that corner meets the other triangle.
    const Segment s_opp(s.p[(si + 1) % 3], s.p[(si + 2) % 3]);
    const Segment t_opp(t.p[(ti + 1) % 3], t.p[(ti + 2) % 3]);
    return CGAL::do_intersect(s_opp, Triangle(t.p[0], t.p[1], t.p[2])) ||
           CGAL::do_intersect(t_opp, Triangle(s.p[0], s.p[1], s.p[2]));
  }
  if (shared == 2) {
    // Common edge: they overlap only when coplanar and folded onto each other.
    int s_other = 0, t_other = 0;
    for (int i = 0; i < 3; ++i) {
      if (s.id[i] != t.id[0] && s.id[i] != t.id[1] && s.id[i] != t.id[2]) s_other = i;
      if (t.id[i] != s.id[0] && t.id[i] != s.id[1] && t.id[i] != s.id[2]) t_other = i;
    }
    const Point& a = s.p[(s_other + 1) % 3];
    const Point& b = s.p[(s_other + 2) % 3];
    const Point& c = s.p[s_other];
    const Point& d = t.p[t_other];
    if (CGAL::orientation(a, b, c, d) != CGAL::COPLANAR) return false;
    // Same side of the line ab within the common plane.
    const Kernel::Vector_3 ab = b - a;
    return CGAL::scalar_product(CGAL::cross_product(ab, c - a), CGAL::cross_product(ab, d - a)) > 0;
  }
  return true;  // the same triangle twice
}

/// Uniform grid of face bounding boxes. Entries are never removed: a face is
/// re-inserted wherever it moves and stale or removed entries are skipped at
/// query time, and the grid is rebuilt (with a cell size following the
/// growing faces) whenever the face count halves.
class FaceGrid {
 public:
  void rebuild(const SurfaceMesh& sm) {
    cells_.clear();
    double length = 0;
    std::size_t count = 0;
    for (const auto e : sm.edges()) {
      length += std::sqrt(CGAL::to_double(
          CGAL::squared_distance(sm.point(sm.vertex(e, 0)), sm.point(sm.vertex(e, 1)))));
      ++count;
    }
    cell_ = count > 0 ? 1.5 * length / static_cast<double>(count) : 1.0;
    if (!(cell_ > 0)) cell_ = 1.0;
    origin_ = to_eigen(sm.point(*sm.vertices().begin()));
    for (const auto f : sm.faces()) insert(sm, f);
    faces_at_build_ = sm.number_of_faces();
    entries_at_build_ = entries_;
    stamp_.assign(sm.num_faces(), 0);
  }

  bool needs_rebuild(const SurfaceMesh& sm) const {
    return 2 * sm.number_of_faces() < faces_at_build_ || entries_ > 4 * entries_at_build_ + 1024;
  }

  void insert(const SurfaceMesh& sm, FaceIndex f) {
    Eigen::Vector3d lo, hi;
    face_box(sm, f, lo, hi);
    for_cells(lo, hi, [&](std::uint64_t key) {
      cells_[key].push_back(static_cast<std::uint32_t>(f.idx()));
      ++entries_;
    });
  }

  /// Calls visit(face) once for each face whose cells overlap the box.
  template <typename Visit>
  bool any_in_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Visit&& visit) {
    ++current_;
    bool found = false;
    for_cells(lo, hi, [&](std::uint64_t key) {
      if (found) return;
      const auto it = cells_.find(key);
      if (it == cells_.end()) return;
      for (const std::uint32_t f : it->second) {
        if (stamp_[f] == current_) continue;
        stamp_[f] = current_;
        if (visit(FaceIndex(f))) {
          found = true;
          return;
        }
      }
    });
    return found;
  }

  static void face_box(const SurfaceMesh& sm, FaceIndex f, Eigen::Vector3d& lo,
                       Eigen::Vector3d& hi) {
    lo.setConstant(std::numeric_limits<double>::infinity());
    hi = -lo;
    for (const auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      const Eigen::Vector3d p = to_eigen(sm.point(v));
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }

 private:
  template <typename Fn>
  void for_cells(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Fn&& fn) const {
    constexpr std::int64_t kBias = std::int64_t{1} << 20;
    std::array<std::int64_t, 3> a{}, b{};
    for (int k = 0; k < 3; ++k) {
      a[k] = static_cast<std::int64_t>(std::floor((lo(k) - origin_(k)) / cell_)) + kBias;
      b[k] = static_cast<std::int64_t>(std::floor((hi(k) - origin_(k)) / cell_)) + kBias;
      a[k] = std::clamp<std::int64_t>(a[k], 0, (kBias << 1) - 1);
      b[k] = std::clamp<std::int64_t>(b[k], 0, (kBias << 1) - 1);
    }
    for (std::int64_t i = a[0]; i <= b[0]; ++i)
      for (std::int64_t j = a[1]; j <= b[1]; ++j)
        for (std::int64_t k = a[2]; k <= b[2]; ++k)
          fn(static_cast<std::uint64_t>((i << 42) | (j << 21) | k));
  }

  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t current_ = 0;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_ = 1.0;
  std::size_t faces_at_build_ = 0, entries_ = 0, entries_at_build_ = 0;
};

/// Uniform hash grid of the points the surface must keep enclosed.
class PointGrid {
 public:
  PointGrid(MatrixCRef P, double cell) : P_(P), cell_(cell > 0 ? cell : 1.0) {
    if (P.rows() > 0) origin_ = P.colwise().minCoeff().transpose();
    for (Index i = 0; i < P.rows(); ++i) cells_[key(cell_of(P.row(i).transpose()))].push_back(i);
  }

  /// Calls visit(point) for the points in cells overlapping the box; stops
  /// and returns true as soon as visit does.
  template <typename Visit>
  bool any_in_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Visit&& visit) const {
    const Eigen::Array3i a = cell_of(lo), b = cell_of(hi);
    for (int i = a(0); i <= b(0); ++i)
      for (int j = a(1); j <= b(1); ++j)
        for (int k = a(2); k <= b(2); ++k) {
          const auto it = cells_.find(key(Eigen::Array3i(i, j, k)));
          if (it == cells_.end()) continue;
          for (const Index p : it->second)
            if (visit(Eigen::Vector3d(P_.row(p).transpose()))) return true;
        }
    return false;
  }

 private:
  Eigen::Array3i cell_of(const Eigen::Vector3d& x) const {
    const Eigen::Array3d c = ((x - origin_).array() / cell_).floor();
    return c.max(-(1 << 20) + 1).min((1 << 20) - 1).cast<int>();
  }
  static std::uint64_t key(const Eigen::Array3i& c) {
    constexpr std::int64_t kBias = std::int64_t{1} << 20;
    return static_cast<std::uint64_t>(((c(0) + kBias) << 42) | ((c(1) + kBias) << 21) | (c(2) + kBias));
  }

  MatrixCRef P_;
  double cell_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::unordered_map<std::uint64_t, std::vector<Index>> cells_;
};

/// Whether q lies in the tetrahedron (a, b, c, d), boundary included, with a
/// relative tolerance that errs on the inside.
bool in_tetrahedron(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
  const auto det = [](const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                      const Eigen::Vector3d& p2, const Eigen::Vector3d& p3) {
    return (p1 - p0).dot((p2 - p0).cross(p3 - p0));
  };
  const double total = det(a, b, c, d);
  const double scale = std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (d - a).squaredNorm()});
  const double eps = 1e-12 * std::pow(scale, 1.5);
  const double s0 = det(q, b, c, d), s1 = det(a, q, c, d), s2 = det(a, b, q, d), s3 = det(a, b, c, q);
  if (std::abs(total) <= eps) return false;  // flat: sweeps no volume
  const double sign = total > 0 ? 1.0 : -1.0;
  return sign * s0 >= -eps && sign * s1 >= -eps && sign * s2 >= -eps && sign * s3 >= -eps;
}


/// State shared by the cost, placement, filter and visitor policies.
struct HullState {
  SurfaceMesh& sm;
  Index target = 4;
  Index live = 0;
  Index initial = 0;
  std::vector<Eigen::Matrix4d> quadric;  ///< per vertex index
  FaceGrid grid;
  const std::function<bool(double)>* progress = nullptr;
  HullSimplifyStats stats;
  double tolerance = 0;  ///< slack of the plane constraints (round-off only)
  double uniformity = 0;  ///< weight of the squared edge length in the cost
  std::vector<double> importance;  ///< per vertex index (empty: all 1)

  double importance_of(VertexIndex a, VertexIndex b) const {
    if (importance.empty()) return 1.0;
    return std::max(importance[a.idx()], importance[b.idx()]);
  }

  explicit HullState(SurfaceMesh& mesh) : sm(mesh) {}

  /// Area-weighted plane quadrics (Garland and Heckbert), plus a tiny pull to
  /// each vertex's own position so that flat regions stay well posed.
  void initialise_quadrics() {
    quadric.assign(sm.num_vertices(), Eigen::Matrix4d::Zero());
    std::vector<double> area(sm.num_vertices(), 0.0);
    for (const auto f : sm.faces()) {
      std::array<VertexIndex, 3> v{};
      int c = 0;
      for (const auto x : CGAL::vertices_around_face(sm.halfedge(f), sm)) v[c++] = x;
      const Eigen::Vector3d a = to_eigen(sm.point(v[0])), b = to_eigen(sm.point(v[1])),
                            d = to_eigen(sm.point(v[2]));
      Eigen::Vector3d n = (b - a).cross(d - a);
      const double twice_area = n.norm();
      if (!(twice_area > 0)) continue;
      n /= twice_area;
      // (four scalars, not `plane << n, d`: g++ 12 misreads that AVX block copy
      // as reading past n and warns -Warray-bounds)
      const Eigen::Vector4d plane(n.x(), n.y(), n.z(), -n.dot(a));
      const Eigen::Matrix4d K = (0.5 * twice_area) * plane * plane.transpose();
      for (const VertexIndex x : v) {
        quadric[x.idx()] += K;
        area[x.idx()] += twice_area / 6.0;
      }
    }
    for (const auto v : sm.vertices()) {
      const Eigen::Vector3d p = to_eigen(sm.point(v));
      const double w = 1e-3 * area[v.idx()];
      Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
      P.topLeftCorner<3, 3>().setIdentity();
      P.topRightCorner<3, 1>() = -p;
      P.bottomLeftCorner<1, 3>() = -p.transpose();
      P(3, 3) = p.squaredNorm();
      quadric[v.idx()] += w * P;
    }
  }

  static double evaluate(const Eigen::Matrix4d& Q, const Eigen::Vector3d& x) {
    const Eigen::Vector4d h(x.x(), x.y(), x.z(), 1.0);  // see initialise_quadrics
    return h.dot(Q * h);
  }

  /// The lowest-quadric point outside every plane n_i . x >= d_i, or false.
  template <typename P>
  bool place(const P& profile, Eigen::Vector3d& out) const {
    const Eigen::Matrix4d Q = quadric[profile.v0().idx()] + quadric[profile.v1().idx()];
    const auto& triangles = profile.triangles();
    const std::size_t m = triangles.size();
    Eigen::Matrix<double, Eigen::Dynamic, 3> N(static_cast<Index>(m), 3);
    Eigen::VectorXd d(static_cast<Index>(m));
    Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();
    Index rows = 0;
    for (const auto& t : triangles) {
      const Eigen::Vector3d a = to_eigen(sm.point(t.v0)), b = to_eigen(sm.point(t.v1)),
                            c = to_eigen(sm.point(t.v2));
      const Eigen::Vector3d n = (b - a).cross(c - a);
      mean_normal += n;
      const double len = n.norm();
      if (!(len > 0)) continue;
      N.row(rows) = n.transpose() / len;
      d(rows) = N.row(rows).dot(a);
      ++rows;
    }
    N.conservativeResize(rows, 3);
    d.conservativeResize(rows);
    const auto slack = [&](const Eigen::Vector3d& x, Index& worst) {
      double s = std::numeric_limits<double>::infinity();
      worst = -1;
      for (Index i = 0; i < rows; ++i) {
        const double r = N.row(i).dot(x) - d(i);
        if (r < s) {
          s = r;
          worst = i;
        }
      }
      return s;
    };

    const Eigen::Matrix3d A = Q.topLeftCorner<3, 3>();
    const Eigen::Vector3d rhs = -Q.topRightCorner<3, 1>();
    double best_cost = std::numeric_limits<double>::infinity();
    bool found = false;
    const auto consider = [&](const Eigen::Vector3d& x) {
      if (!x.allFinite()) return;
      Index worst = -1;
      if (slack(x, worst) < -tolerance) return;
      const double cost = evaluate(Q, x);
      if (cost < best_cost) {
        best_cost = cost;
        out = x;
        found = true;
      }
    };

    // Quadric optimum, then greedily with the most violated planes made
    // active (at most three: a point in 3D).
    Eigen::Vector3d x = A.ldlt().solve(rhs);
    std::vector<Index> active;
    for (int round = 0; round <= 3 && x.allFinite(); ++round) {
      Index worst = -1;
      if (slack(x, worst) >= -tolerance) {
        consider(x);
        break;
      }
      if (round == 3) break;
      active.push_back(worst);
      const Index k = static_cast<Index>(active.size());
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 + k, 3 + k);
      Eigen::VectorXd b(3 + k);
      K.topLeftCorner<3, 3>() = A;
      b.head<3>() = rhs;
      for (Index i = 0; i < k; ++i) {
        K.block(0, 3 + i, 3, 1) = N.row(active[static_cast<std::size_t>(i)]).transpose();
        K.block(3 + i, 0, 1, 3) = N.row(active[static_cast<std::size_t>(i)]);
        b(3 + i) = d(active[static_cast<std::size_t>(i)]);
      }
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
      if (lu.rank() < 3 + k) break;
      x = lu.solve(b).head<3>();
    }
    if (found) return true;

    // Fallback: the edge's end points and midpoint, pushed out along the mean
    // normal just far enough to clear every plane.
    const double nlen = mean_normal.norm();
    if (!(nlen > 0)) return false;
    const Eigen::Vector3d dir = mean_normal / nlen;
    const Eigen::Vector3d p0 = to_eigen(profile.p0()), p1 = to_eigen(profile.p1());
    for (const Eigen::Vector3d& start : {Eigen::Vector3d(0.5 * (p0 + p1)), p0, p1}) {
      double lo = 0, hi = std::numeric_limits<double>::infinity();
      bool ok = true;
      for (Index i = 0; i < rows && ok; ++i) {
        const double r = N.row(i).dot(start) - d(i);
        const double rate = N.row(i).dot(dir);
        if (rate > 1e-12) lo = std::max(lo, -r / rate);
        else if (rate < -1e-12) hi = std::min(hi, -r / rate);
        else if (r < -tolerance) ok = false;
      }
      if (ok && lo <= hi) consider(start + lo * dir);
    }
    return found;
  }

  /// Whether the faces made by moving the edge's vertices to `x` would fold,
  /// flip, or cross another face.
  template <typename P>
  bool collapse_breaks_surface(const P& profile, const Point& x) {
    const std::uint32_t merged = static_cast<std::uint32_t>(profile.v0().idx());
    const std::uint32_t gone = static_cast<std::uint32_t>(profile.v1().idx());
    const auto& triangles = profile.triangles();
    std::size_t first = 0;
    if (profile.left_face_exists()) ++first;
    if (profile.right_face_exists()) ++first;
    std::vector<IdTriangle> star;
    star.reserve(triangles.size());
    for (std::size_t i = first; i < triangles.size(); ++i) {
      const auto& t = triangles[i];
      // The second corner of each profile triangle is the one that moves.
      const Point& a = sm.point(t.v0);
      const Point& old = sm.point(t.v1);
      const Point& c = sm.point(t.v2);
      if (CGAL::collinear(a, x, c)) return true;
      const Kernel::Vector_3 n_old = CGAL::cross_product(old - a, c - a);
      const Kernel::Vector_3 n_new = CGAL::cross_product(x - a, c - a);
      if (!(CGAL::scalar_product(n_old, n_new) > 0)) return true;
      star.push_back({{static_cast<std::uint32_t>(t.v0.idx()), merged,
                       static_cast<std::uint32_t>(t.v2.idx())},
                      {a, x, c}});
    }
    for (std::size_t i = 0; i < star.size(); ++i)
      for (std::size_t j = i + 1; j < star.size(); ++j)
        if (triangles_meet(star[i], star[j])) return true;

    // The faces around both vertices are replaced by the star.
    return star_crosses_surface(star, [&](std::uint32_t u) { return u == merged || u == gone; });
  }

  /// Whether a triangle of the star crosses a face of the surface other than
  /// those the star replaces, the faces with a vertex for which `replaced` holds.
  template <typename Replaced>
  bool star_crosses_surface(const std::vector<IdTriangle>& star, Replaced replaced) {
    for (const IdTriangle& t : star) {
      Eigen::Vector3d lo = to_eigen(t.p[0]), hi = lo;
      for (int c = 1; c < 3; ++c) {
        lo = lo.cwiseMin(to_eigen(t.p[c]));
        hi = hi.cwiseMax(to_eigen(t.p[c]));
      }
      const bool hit = grid.any_in_box(lo, hi, [&](FaceIndex f) {
        if (sm.is_removed(f)) return false;
        IdTriangle other{};
        int c = 0;
        for (const auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
          if (replaced(static_cast<std::uint32_t>(v.idx()))) return false;
          other.id[c] = static_cast<std::uint32_t>(v.idx());
          other.p[c] = sm.point(v);
          ++c;
        }
        Eigen::Vector3d olo, ohi;
        FaceGrid::face_box(sm, f, olo, ohi);
        if ((olo.array() > hi.array()).any() || (ohi.array() < lo.array()).any()) return false;
        return triangles_meet(t, other);
      });
      if (hit) return true;
    }
    return false;
  }

  /// Whether moving vertex v to x would flip, fold or cross faces, sweep
  /// over a point or bring the surface within `margin` of one.
  bool move_breaks_surface(VertexIndex v, const Point& x, const PointGrid& points, double margin) {
    const std::uint32_t id = static_cast<std::uint32_t>(v.idx());
    const Eigen::Vector3d old = to_eigen(sm.point(v)), nx = to_eigen(x);
    std::vector<IdTriangle> star;
    std::vector<std::array<Eigen::Vector3d, 2>> links;
    for (const auto h : CGAL::halfedges_around_target(sm.halfedge(v), sm)) {
      if (sm.is_border(h)) return true;
      // The face of h is (source, v, next target) in orientation order.
      const VertexIndex a = sm.source(h), b = sm.target(sm.next(h));
      const Point& pa = sm.point(a);
      const Point& pb = sm.point(b);
      if (CGAL::collinear(pa, x, pb)) return true;
      const Kernel::Vector_3 n_old = CGAL::cross_product(sm.point(v) - pa, pb - pa);
      const Kernel::Vector_3 n_new = CGAL::cross_product(x - pa, pb - pa);
      if (!(CGAL::scalar_product(n_old, n_new) > 0)) return true;
      star.push_back({{static_cast<std::uint32_t>(a.idx()), id, static_cast<std::uint32_t>(b.idx())},
                      {pa, x, pb}});
      links.push_back({to_eigen(pa), to_eigen(pb)});
      // Fold across the link edge (a, b) with the face beyond it.
      const auto across = sm.opposite(sm.prev(h));  // a -> b, in the face beyond
      if (!sm.is_border(across)) {
        const Eigen::Vector3d c = to_eigen(sm.point(sm.target(sm.next(across))));
        const Eigen::Vector3d ea = to_eigen(pa), eb = to_eigen(pb);
        const Eigen::Vector3d n1 = (nx - ea).cross(eb - ea), n2 = (eb - ea).cross(c - ea);
        if (n1.dot(n2) < -0.95 * n1.norm() * n2.norm()) return true;
      }
    }
    for (std::size_t i = 0; i < star.size(); ++i) {
      const std::size_t j = (i + 1) % star.size();
      const Eigen::Vector3d n1 = (nx - links[i][0]).cross(links[i][1] - links[i][0]);
      const Eigen::Vector3d n2 = (nx - links[j][0]).cross(links[j][1] - links[j][0]);
      if (n1.dot(n2) < -0.95 * n1.norm() * n2.norm()) return true;
      for (std::size_t k = i + 1; k < star.size(); ++k)
        if (triangles_meet(star[i], star[k])) return true;
    }
    Eigen::Vector3d lo = old.cwiseMin(nx), hi = old.cwiseMax(nx);
    for (const auto& l : links) {
      lo = lo.cwiseMin(l[0]).cwiseMin(l[1]);
      hi = hi.cwiseMax(l[0]).cwiseMax(l[1]);
    }
    if (star_crosses_surface(star, [id](std::uint32_t u) { return u == id; })) return true;
    // The region between the old and the new star is covered by the
    // tetrahedra (old, new, a, b): a point there would change sides.
    const Eigen::Vector3d pad = Eigen::Vector3d::Constant(margin);
    const double margin2 = margin * margin;
    return points.any_in_box(lo - pad, hi + pad, [&](const Eigen::Vector3d& q) {
      for (const auto& l : links) {
        if (in_tetrahedron(q, old, nx, l[0], l[1])) return true;
        if (squared_distance_to_triangle(q, nx, l[0], l[1]) < margin2) return true;
      }
      return false;
    });
  }

  /// Constrained uniform-Laplacian relaxation: rounder triangles and a
  /// smaller |L C|, the quantity the encoder's regularization minimises.
  void relax(MatrixCRef P, int passes, double margin) {
    if (passes <= 0 || P.rows() == 0) return;
    grid.rebuild(sm);
    double length = 0;
    for (const auto e : sm.edges())
      length += std::sqrt(CGAL::to_double(
          CGAL::squared_distance(sm.point(sm.vertex(e, 0)), sm.point(sm.vertex(e, 1)))));
    length /= static_cast<double>(std::max<std::size_t>(1, sm.number_of_edges()));
    const PointGrid points(P, length);
    for (int pass = 0; pass < passes; ++pass) {
      Index moved = 0;
      for (const auto v : sm.vertices()) {
        Eigen::Vector3d centre = Eigen::Vector3d::Zero();
        int count = 0;
        for (const auto u : CGAL::vertices_around_target(sm.halfedge(v), sm)) {
          centre += to_eigen(sm.point(u));
          ++count;
        }
        if (count == 0) continue;
        centre /= count;
        const Eigen::Vector3d p = to_eigen(sm.point(v));
        // Tangential part first: it evens the triangles without moving the
        // surface toward the points; the full move also lowers |L C|.
        Eigen::Vector3d normal = Eigen::Vector3d::Zero();
        for (const auto h : CGAL::halfedges_around_target(sm.halfedge(v), sm)) {
          const Eigen::Vector3d a = to_eigen(sm.point(sm.source(h))),
                                b = to_eigen(sm.point(sm.target(sm.next(h))));
          normal += (p - a).cross(b - a);
        }
        if (normal.norm() > 0) normal.normalize();
        const Eigen::Vector3d full = centre - p;
        const Eigen::Vector3d tangential = full - full.dot(normal) * normal;
        for (const Eigen::Vector3d& delta :
             {Eigen::Vector3d(0.5 * full), Eigen::Vector3d(0.5 * tangential),
              Eigen::Vector3d(0.2 * tangential)}) {
          const Eigen::Vector3d x = p + delta;
          const Point px(x(0), x(1), x(2));
          if (move_breaks_surface(v, px, points, margin)) continue;
          sm.point(v) = px;
          for (const auto f : CGAL::faces_around_target(sm.halfedge(v), sm))
            if (f != SurfaceMesh::null_face()) grid.insert(sm, f);
          ++moved;
          break;
        }
      }
      stats.relax_moves += moved;
      if (moved == 0) break;
    }
  }

  void collapsed(VertexIndex v) {
    --live;
    ++stats.collapses;
    if (grid.needs_rebuild(sm)) {
      grid.rebuild(sm);
    } else {
      for (const auto f : CGAL::faces_around_target(sm.halfedge(v), sm))
        if (f != SurfaceMesh::null_face()) grid.insert(sm, f);
    }
    if (progress != nullptr && *progress && (stats.collapses & 255) == 0) {
      const double span = static_cast<double>(std::max<Index>(1, initial - target));
      const double fraction = std::clamp(static_cast<double>(initial - live) / span, 0.0, 1.0);
      if (!(*progress)(fraction)) throw Cancelled("cage simplification cancelled");
    }
  }
};

/// Cost policy; it owns the quadric updates, as CGAL's Garland-Heckbert policies.
class HullPolicy {
 public:
  using Update_tag = CGAL::Tag_true;

  explicit HullPolicy(HullState& state) : state_(&state) {}

  template <typename Mesh, typename PointMap, typename Traits>
  void initialize(const Mesh&, const PointMap&, const Traits&) const {
    state_->initialise_quadrics();
  }

  template <typename P, typename V>
  void update_after_collapse(const P& profile, const V kept) const {
    state_->quadric[kept.idx()] =
        state_->quadric[profile.v0().idx()] + state_->quadric[profile.v1().idx()];
    if (!state_->importance.empty())
      state_->importance[kept.idx()] = state_->importance_of(profile.v0(), profile.v1());
  }

  template <typename P>
  boost::optional<double> operator()(const P& profile,
                                     const boost::optional<Point>& placement) const {
    if (!placement) return boost::none;
    const Eigen::Matrix4d Q =
        state_->quadric[profile.v0().idx()] + state_->quadric[profile.v1().idx()];
    const double area = Q.topLeftCorner<3, 3>().trace();
    const double length2 = (to_eigen(profile.p0()) - to_eigen(profile.p1())).squaredNorm();
    return state_->importance_of(profile.v0(), profile.v1()) *
           (HullState::evaluate(Q, to_eigen(*placement)) + state_->uniformity * area * length2);
  }

 private:
  HullState* state_;
};

class HullPlacement {
 public:
  explicit HullPlacement(HullState& state) : state_(&state) {}
  template <typename P>
  boost::optional<Point> operator()(const P& profile) const {
    Eigen::Vector3d x;
    if (!state_->place(profile, x)) {
      ++state_->stats.refused_no_placement;
      return boost::none;
    }
    return Point(x(0), x(1), x(2));
  }

 private:
  HullState* state_;
};

class IntersectionFilter {
 public:
  explicit IntersectionFilter(HullState& state) : state_(&state) {}
  template <typename P>
  boost::optional<Point> operator()(const P& profile, boost::optional<Point> op) const {
    if (!op) return op;
    if (state_->collapse_breaks_surface(profile, *op)) {
      ++state_->stats.refused_intersection;
      return boost::none;
    }
    return op;
  }

 private:
  HullState* state_;
};

class VertexCountStop {
 public:
  explicit VertexCountStop(const HullState& state) : state_(&state) {}
  template <typename F, typename P>
  bool operator()(const F&, const P&, std::size_t, std::size_t) const {
    return state_->live <= state_->target;
  }

 private:
  const HullState* state_;
};

struct HullVisitor : SMS::Edge_collapse_visitor_base<SurfaceMesh> {
  explicit HullVisitor(HullState& state) : state_(&state) {}
  template <typename P>
  void OnCollapsed(const P&, const VertexIndex& v) {
    state_->collapsed(v);
  }
  HullState* state_;
};

}  // namespace

Mesh simplify_enclosing(const Mesh& mesh, MatrixCRef points, const HullSimplifyOptions& options,
                        HullSimplifyStats* stats) {
  SurfaceMesh sm;
  std::vector<VertexIndex> vi;
  vi.reserve(static_cast<std::size_t>(mesh.V.rows()));
  for (Index i = 0; i < mesh.V.rows(); ++i)
    vi.push_back(sm.add_vertex(Point(mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2))));
  for (Index f = 0; f < mesh.F.rows(); ++f)
    if (sm.add_face(vi[mesh.F(f, 0)], vi[mesh.F(f, 1)], vi[mesh.F(f, 2)]) ==
        SurfaceMesh::null_face())
      throw InvalidInputError("simplify_enclosing: the surface is not an oriented 2-manifold");

  HullState state(sm);
  state.target = options.target_vertices;
  state.live = static_cast<Index>(sm.number_of_vertices());
  state.initial = state.live;
  state.progress = &options.progress;
  const double diag = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  state.tolerance = 1e-12 * diag;
  state.uniformity = options.uniformity;
  if (!options.importance.empty()) {
    if (static_cast<Index>(options.importance.size()) != mesh.V.rows())
      throw InvalidInputError("simplify_enclosing: one importance per vertex is needed");
    state.importance = options.importance;
  }
  state.grid.rebuild(sm);

  if (state.live > options.target_vertices) {
    HullPolicy cost(state);
    HullPlacement placement(state);
    IntersectionFilter filter(state);
    VertexCountStop stop(state);
    HullVisitor visitor(state);
    SMS::edge_collapse(sm, stop,
                       CGAL::parameters::get_cost(cost)
                           .get_placement(placement)
                           .filter(filter)
                           .visitor(visitor));
  }
  state.relax(points, options.relax_passes, options.margin);
  sm.collect_garbage();
  if (stats != nullptr) *stats = state.stats;

  Mesh out;
  out.V.resize(static_cast<Index>(sm.number_of_vertices()), 3);
  for (const auto v : sm.vertices()) {
    const Point& p = sm.point(v);
    out.V.row(static_cast<Index>(v.idx())) << p.x(), p.y(), p.z();
  }
  out.F.resize(static_cast<Index>(sm.number_of_faces()), 3);
  for (const auto f : sm.faces()) {
    int c = 0;
    for (const auto v : CGAL::vertices_around_face(sm.halfedge(f), sm))
      out.F(static_cast<Index>(f.idx()), c++) = static_cast<int>(v.idx());
  }
  return out;
}

}  // namespace cager::internal
