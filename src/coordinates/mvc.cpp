// Mean value coordinates for closed triangle meshes (Ju, Schaefer, Warren 2005).
//
// For a point x and a cage triangle T with unit directions u_k = (p_k - x) / d_k,
// the paper writes the integral of u over T's spherical triangle, the mean
// vector m_T, as sum_k (theta_k / 2) n_k, where theta_k is the arc
// opposite u_k and n_k the unit normal of the plane through x and that arc.
// Expanding m_T = sum_k wt_k u_k gives the paper's per-triangle weights
//   wt_k = (theta_k - c_{k+1} theta_{k-1} - c_{k-1} theta_{k+1}) / (sin(theta_{k+1}) s_{k-1}),
// with c, s the cosine and signed sine of the spherical angles. We evaluate the
// same quantity in the equivalent vector form
//   wt_k = (m_T . N_k) / det[u_0 u_1 u_2],   N_k = u_{k+1} x u_{k+2},
// because it needs neither acos nor sqrt(1 - c^2) (both lose half the digits
// near degenerate spherical triangles) and because every quantity it uses lives
// on an edge (theta_e = atan2(|u_a x u_b|, u_a . u_b) and N_e = u_a x u_b), so
// the transcendental work is done once per cage edge, not twice. Since
// theta_k n_k = (theta_k / |N_k|) N_k and sum_k N_k = (u_1 - u_0) x (u_2 - u_0),
// m_T is accumulated as half that cross product plus the per-edge remainders
// (theta_e / |N_e| - 1) N_e / 2: for a small spherical triangle (a far or small
// face) the O(theta) terms of the plain sum cancel to O(theta^2), and this
// split computes the O(theta^2) part directly instead. The sign of
// det[u] carries the paper's sign(det) factor: back-facing triangles subtract.
// The MVC weight of cage vertex v is then sum_T wt_v / d_v, normalised.
//
// Boundary cases (all distances relative to the cage's bounding-box diagonal):
// at a vertex the weight is that vertex's, on an edge the linear interpolation
// of its two vertices, on a face its barycentric coordinates; a face whose
// plane contains x while x lies outside it subtends no solid angle and is
// skipped. A point close to the plane of a face but outside it, at height h,
// is the ill-conditioned case of the closed form: the face's contribution is
// O(h) while the formula computes it as a ratio of O(h^2) and O(h) terms, so
// round-off grows like 1/h. There the contribution is, exactly, h times a
// smooth function of h^2 (the integral over the face of h |y - x|^-4), so it is
// evaluated at a safe height h0 on the same side and scaled by h / h0.
//
// Points are evaluated kLanes at a time (lane_weights): every vertex, edge
// and face quantity above is an Eigen array of one value per point, so the
// arithmetic runs in SIMD registers. A point of the batch that meets any
// boundary case (near a vertex, an edge or a face's plane) is evaluated again
// alone by point_weights, which handles them; the batch path is the common
// case only, with the same formula in the same order.

#include <cager/coordinates/mvc.hpp>
#include <cager/errors.hpp>
#include <cager/mesh.hpp>

#include "internal/checks.hpp"
#include "internal/parallel.hpp"
#include "internal/progress.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

// arc_angle and the batch path pass GCC/clang vectors (VecD) between functions
// of this file only, so the ABI change GCC notes for them without AVX is moot.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace cager {
namespace {

using Vec3 = Eigen::Vector3d;

// Below |h| < kLiftRatio * rho (rho: distance from x's projection to the face)
// the face's contribution is evaluated by lifting. The lift's truncation error
// grows like kLiftRatio^2 relative to that small contribution, the direct
// formula's round-off just above the switch like 1e-16 / kLiftRatio; with 1e-4
// the weights near such planes are within about 1e-12 of a long-double
// evaluation, where the direct formula alone was off by up to 1e-6.
constexpr double kLiftRatio = 1e-4;

// The angle atan2(s, c) in [0, pi] for s >= 0. glibc's atan2 switches the
// rounding mode on every call and took a third of the run time; this one
// reduces to |t| <= tan(pi/8) with one division and evaluates a degree-10
// polynomial in t^2 (a Chebyshev fit of (atan(t) - t) / t^3 of relative error
// below 1e-17) by Estrin's scheme: within 3 ulp of atan2, twice as fast.
// T is double, or the GCC/clang vector of one double per lane of the batch
// path (VecD below), where the branches become compares and blends.
template <typename T>
T arc_angle(T s, T c) {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kTanPiOver8 = 0.41421356237309504880;
  constexpr double a0 = -0.333333333333333301597, a1 = 0.199999999999955206778,
                   a2 = -0.142857142846665429225, a3 = 0.111111110152563617275,
                   a4 = -0.0909090457812390189048, a5 = 0.0769218319082608656369,
                   a6 = -0.066645114473819480001, a7 = 0.0585814891280220988165,
                   a8 = -0.0508544973794025986132, a9 = 0.0392316582955871913028,
                   a10 = -0.0191768871190622589893;
  const T ac = c < 0.0 ? -c : c;
  const auto steep = s > ac;
  const T num = steep ? ac : s, den = steep ? s : ac;
  const auto reduce = num > kTanPiOver8 * den;
  // den = 0 (s = c = 0) divides 0 by 0: the angle there is set to 0 below.
  const T t = (reduce ? num - den : num) / (reduce ? num + den : den);
  const T z = t * t, z2 = z * z, z4 = z2 * z2, z8 = z4 * z4;
  const T p = ((a0 + a1 * z) + z2 * (a2 + a3 * z)) + z4 * ((a4 + a5 * z) + z2 * (a6 + a7 * z)) +
              z8 * ((a8 + a9 * z) + z2 * a10);
  T a = (reduce ? T{} + kPi / 4.0 : T{}) + (t + t * z * p);
  a = steep ? kPi / 2.0 - a : a;
  a = c < 0.0 ? kPi - a : a;
  return den > 0.0 ? a : T{};
}

struct Edge {
  int a = 0, b = 0;  // a < b
  double length = 0.0;
};

struct Face {
  std::array<int, 3> v{};        // vertex indices
  std::array<int, 3> e{};        // edge opposite v[k]
  std::array<double, 3> sign{};  // +1 if edge k runs v[k+1] -> v[k+2] as stored (a -> b)
  Vec3 normal = Vec3::Zero();    // unit normal (orientation of v)
  double offset = 0.0;           // normal . p_{v0}
  double twice_area = 0.0;
  bool degenerate = false;
};

struct Cage {
  std::vector<Vec3> vertices;
  std::vector<Edge> edges;
  std::vector<Face> faces;
  double tolerance = 0.0;  // epsilon * diagonal
};

Cage build_cage(MatrixCRef C, IndexMatrixCRef CF, double epsilon) {
  Cage cage;
  const Index nv = C.rows();
  cage.vertices.resize(static_cast<std::size_t>(nv));
  for (Index i = 0; i < nv; ++i) cage.vertices[static_cast<std::size_t>(i)] = C.row(i).transpose();
  const double diagonal = (C.colwise().maxCoeff() - C.colwise().minCoeff()).norm();
  cage.tolerance = epsilon * diagonal;

  std::unordered_map<std::uint64_t, int> edge_index;
  edge_index.reserve(static_cast<std::size_t>(CF.rows()) * 2);
  cage.faces.resize(static_cast<std::size_t>(CF.rows()));
  for (Index t = 0; t < CF.rows(); ++t) {
    Face& f = cage.faces[static_cast<std::size_t>(t)];
    for (int k = 0; k < 3; ++k) f.v[k] = CF(t, k);
    for (int k = 0; k < 3; ++k) {
      const int from = f.v[(k + 1) % 3], to = f.v[(k + 2) % 3];
      const int a = std::min(from, to), b = std::max(from, to);
      const std::uint64_t key =
          (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
      auto [it, inserted] = edge_index.try_emplace(key, static_cast<int>(cage.edges.size()));
      if (inserted) {
        const Vec3& pa = cage.vertices[static_cast<std::size_t>(a)];
        const Vec3& pb = cage.vertices[static_cast<std::size_t>(b)];
        cage.edges.push_back({a, b, (pb - pa).norm()});
      }
      f.e[k] = it->second;
      f.sign[k] = from == a ? 1.0 : -1.0;
    }
    const Vec3& p0 = cage.vertices[static_cast<std::size_t>(f.v[0])];
    const Vec3& p1 = cage.vertices[static_cast<std::size_t>(f.v[1])];
    const Vec3& p2 = cage.vertices[static_cast<std::size_t>(f.v[2])];
    const Vec3 n = (p1 - p0).cross(p2 - p0);
    f.twice_area = n.norm();
    // A face smaller than the tolerance squared subtends no measurable solid
    // angle and has no well-defined plane; its edges still catch points on it.
    f.degenerate = !(f.twice_area > cage.tolerance * cage.tolerance) || f.v[0] == f.v[1] ||
                   f.v[1] == f.v[2] || f.v[0] == f.v[2];
    if (!f.degenerate) {
      f.normal = n / f.twice_area;
      f.offset = f.normal.dot(p0);
    }
  }
  return cage;
}

// Weights wt_k (before division by d_k) of one triangle for unit directions u.
// The standalone form of the per-edge evaluation in point_weights.
std::array<double, 3> triangle_weights(const std::array<Vec3, 3>& u) {
  std::array<Vec3, 3> N;
  Vec3 m = 0.5 * (u[1] - u[0]).cross(u[2] - u[0]);
  for (int k = 0; k < 3; ++k) {
    const Vec3& ua = u[(k + 1) % 3];
    const Vec3& ub = u[(k + 2) % 3];
    N[k] = ua.cross(ub);
    const double s = N[k].norm();
    if (s > 0.0) m += (0.5 * (arc_angle(s, ua.dot(ub)) / s - 1.0)) * N[k];
  }
  const double det = u[0].dot(N[0]);
  if (det == 0.0) return {0.0, 0.0, 0.0};
  return {m.dot(N[0]) / det, m.dot(N[1]) / det, m.dot(N[2]) / det};
}

double segment_distance(const Vec3& x, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((x - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (x - (a + t * ab)).norm();
}

// Per-point scratch, allocated once per chunk of points.
struct Workspace {
  std::vector<Vec3> u;        // unit directions to the vertices
  std::vector<double> inv_d;  // 1 / distance to the vertices
  std::vector<double> d;      // distance to the vertices
  std::vector<Vec3> edge_m;   // (theta_e / |N_e| - 1) / 2 * N_e
  std::vector<Vec3> edge_n;   // N_e = u_a x u_b
  explicit Workspace(const Cage& cage)
      : u(cage.vertices.size()),
        inv_d(cage.vertices.size()),
        d(cage.vertices.size()),
        edge_m(cage.edges.size()),
        edge_n(cage.edges.size()) {}
};

// Contribution of face f to row for a point x at the small signed height h
// above f's plane (along its normal), outside f: evaluated at height h0 on the
// same side, scaled by |h| / h0.
void add_lifted(const Cage& cage, const Face& f, const Vec3& x, double h, double h0, double* row) {
  const Vec3 lifted = x + (std::copysign(h0, h) - h) * f.normal;
  std::array<Vec3, 3> u;
  std::array<double, 3> d{};
  for (int k = 0; k < 3; ++k) {
    const Vec3 D = cage.vertices[static_cast<std::size_t>(f.v[k])] - lifted;
    d[k] = D.norm();
    u[k] = D / d[k];
  }
  const std::array<double, 3> wt = triangle_weights(u);
  const double scale = std::abs(h) / h0;
  for (int k = 0; k < 3; ++k) row[f.v[k]] += scale * wt[k] / d[k];
}

enum class PointStatus : std::uint8_t { ok, bad_sum };

// Normalises row (#V) to sum 1.
PointStatus normalise(double* row, std::size_t nv) {
  double sum = 0.0;
  for (std::size_t j = 0; j < nv; ++j) sum += row[j];
  if (!(std::abs(sum) > 0.0) || !std::isfinite(sum)) return PointStatus::bad_sum;
  const double inv_sum = 1.0 / sum;
  for (std::size_t j = 0; j < nv; ++j) row[j] *= inv_sum;
  return PointStatus::ok;
}

// The distances and unit directions from x to the vertices, into ws. At a
// vertex: that vertex's unit weight into row (the nearest one, should several
// be within tol), and true.
bool snap_to_vertex(const Cage& cage, const Vec3& x, Workspace& ws, double* row) {
  const std::size_t nv = cage.vertices.size();
  std::size_t nearest = 0;
  double nearest_d = INFINITY;
  for (std::size_t j = 0; j < nv; ++j) {
    const Vec3 D = cage.vertices[j] - x;
    const double dj = D.norm();
    ws.d[j] = dj;
    ws.inv_d[j] = 1.0 / dj;
    ws.u[j] = D * ws.inv_d[j];
    if (dj < nearest_d) {
      nearest_d = dj;
      nearest = j;
    }
  }
  if (nearest_d < cage.tolerance) {
    row[nearest] = 1.0;
    return true;
  }
  return false;
}

// Per edge: the arc it subtends and its plane through x, into ws. On an edge:
// linear interpolation into row (the distance to the edge's line is
// d_a d_b sin(theta) / |ab|), and true.
bool snap_to_edge(const Cage& cage, Workspace& ws, double* row) {
  const double tol = cage.tolerance;
  for (std::size_t e = 0; e < cage.edges.size(); ++e) {
    const Edge& edge = cage.edges[e];
    const Vec3& ua = ws.u[static_cast<std::size_t>(edge.a)];
    const Vec3& ub = ws.u[static_cast<std::size_t>(edge.b)];
    const Vec3 N = ua.cross(ub);
    const double s = N.norm();
    const double c = ua.dot(ub);
    const double da = ws.d[static_cast<std::size_t>(edge.a)];
    const double db = ws.d[static_cast<std::size_t>(edge.b)];
    if (c < 0.0 && da * db * s < tol * edge.length) {
      row[edge.a] = db / (da + db);
      row[edge.b] = da / (da + db);
      return true;
    }
    ws.edge_n[e] = N;
    ws.edge_m[e] = s > 0.0 ? Vec3((0.5 * (arc_angle(s, c) / s - 1.0)) * N) : Vec3::Zero();
  }
  return false;
}

// Writes the (unnormalised, then normalised) weights of x into row (#V, zeroed here).
PointStatus point_weights(const Cage& cage, const Vec3& x, Workspace& ws, double* row) {
  const std::size_t nv = cage.vertices.size();
  const double tol = cage.tolerance;
  std::fill(row, row + nv, 0.0);
  if (snap_to_vertex(cage, x, ws, row) || snap_to_edge(cage, ws, row)) return PointStatus::ok;

  for (const Face& f : cage.faces) {
    if (f.degenerate) continue;
    const double h = f.normal.dot(x) - f.offset;  // signed height of x above the plane
    const double ah = std::abs(h);
    const std::size_t v0 = static_cast<std::size_t>(f.v[0]);
    const std::size_t v1 = static_cast<std::size_t>(f.v[1]);
    const std::size_t v2 = static_cast<std::size_t>(f.v[2]);
    if (ah <= tol || ah < kLiftRatio * std::min({ws.d[v0], ws.d[v1], ws.d[v2]})) {
      // Barycentric coordinates of x's projection onto the plane.
      std::array<double, 3> lambda{};
      double total = 0.0;
      for (int k = 0; k < 3; ++k) {
        const Vec3& pa = cage.vertices[static_cast<std::size_t>(f.v[(k + 1) % 3])];
        const Vec3& pb = cage.vertices[static_cast<std::size_t>(f.v[(k + 2) % 3])];
        lambda[k] = f.normal.dot((pa - x).cross(pb - x));
        total += lambda[k];
      }
      const bool inside = lambda[0] >= 0.0 && lambda[1] >= 0.0 && lambda[2] >= 0.0;
      if (inside && ah <= tol) {
        std::fill(row, row + nv, 0.0);
        for (int k = 0; k < 3; ++k) row[f.v[k]] = lambda[k] / total;
        return PointStatus::ok;
      }
      if (!inside) {
        if (ah <= tol) continue;  // in the plane, outside the face: no solid angle
        const Vec3 projected = x - h * f.normal;
        double rho = INFINITY;
        for (int k = 0; k < 3; ++k)
          rho = std::min(
              rho,
              segment_distance(projected, cage.vertices[static_cast<std::size_t>(f.v[(k + 1) % 3])],
                               cage.vertices[static_cast<std::size_t>(f.v[(k + 2) % 3])]));
        if (ah < kLiftRatio * rho) {
          add_lifted(cage, f, x, h, kLiftRatio * rho, row);
          continue;
        }
      }
    }

    const Vec3 m = 0.5 * (ws.u[v1] - ws.u[v0]).cross(ws.u[v2] - ws.u[v0]) +
                   f.sign[0] * ws.edge_m[static_cast<std::size_t>(f.e[0])] +
                   f.sign[1] * ws.edge_m[static_cast<std::size_t>(f.e[1])] +
                   f.sign[2] * ws.edge_m[static_cast<std::size_t>(f.e[2])];
    const Vec3 N0 = f.sign[0] * ws.edge_n[static_cast<std::size_t>(f.e[0])];
    const Vec3 N1 = f.sign[1] * ws.edge_n[static_cast<std::size_t>(f.e[1])];
    const Vec3 N2 = f.sign[2] * ws.edge_n[static_cast<std::size_t>(f.e[2])];
    const double det = ws.u[v0].dot(N0);
    if (det == 0.0) continue;
    const double inv_det = 1.0 / det;
    row[v0] += m.dot(N0) * inv_det * ws.inv_d[v0];
    row[v1] += m.dot(N1) * inv_det * ws.inv_d[v1];
    row[v2] += m.dot(N2) * inv_det * ws.inv_d[v2];
  }

  return normalise(row, nv);
}

// The batch path: kLanes points at once, one array element per point.
constexpr int kLanes = 4;
using Lane = Eigen::Array<double, kLanes, 1>;
using LaneMask = std::array<bool, kLanes>;
struct Lane3 {
  Lane x, y, z;
};
// The same lanes as a GCC/clang vector, whose comparisons and ?: compile to
// compares and blends (Eigen 3.4 evaluates a select one coefficient at a
// time, and arc_angle's branches on random data mispredict half the time).
using VecD = double __attribute__((vector_size(sizeof(double) * kLanes)));

Lane lane_arc_angle(const Lane& s, const Lane& c) {
  VecD vs, vc;
  std::memcpy(&vs, s.data(), sizeof vs);
  std::memcpy(&vc, c.data(), sizeof vc);
  const VecD a = arc_angle(vs, vc);
  Lane out;
  std::memcpy(out.data(), &a, sizeof a);
  return out;
}

Lane dot(const Lane3& a, const Lane3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Lane3 cross(const Lane3& a, const Lane3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Lane3 minus(const Lane3& a, const Lane3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Lane3 scaled(const Lane& k, const Lane3& a) { return {k * a.x, k * a.y, k * a.z}; }

// The Workspace of a batch: per vertex and per edge, one value per lane.
struct LaneWorkspace {
  std::vector<Lane3> u, edge_m, edge_n;
  std::vector<Lane> d, inv_d;
  explicit LaneWorkspace(const Cage& cage)
      : u(cage.vertices.size()),
        edge_m(cage.edges.size()),
        edge_n(cage.edges.size()),
        d(cage.vertices.size()),
        inv_d(cage.vertices.size()) {}
};

// point_weights for the points x (one per lane) without their boundary
// cases: accumulates each lane's unnormalised weights into rows[lane] (#V,
// zeroed by the caller) and returns the lanes whose point is within the
// tolerance of a vertex or an edge, or near a face's plane (the cases
// point_weights treats apart): their rows are to be computed again alone.
LaneMask lane_weights(const Cage& cage, const Lane3& x, LaneWorkspace& ws, const std::array<double*, kLanes>& rows) {
  const double tol = cage.tolerance;
  Lane nearest = Lane::Constant(INFINITY);
  for (std::size_t j = 0; j < cage.vertices.size(); ++j) {
    const Vec3& v = cage.vertices[j];
    const Lane3 D{v.x() - x.x, v.y() - x.y, v.z() - x.z};
    const Lane dj = dot(D, D).sqrt();
    const Lane inv = dj.inverse();
    ws.d[j] = dj;
    ws.inv_d[j] = inv;
    ws.u[j] = scaled(inv, D);
    nearest = nearest.min(dj);
  }
  LaneMask apart{};
  for (int l = 0; l < kLanes; ++l) apart[l] = nearest[l] < tol;
  for (std::size_t e = 0; e < cage.edges.size(); ++e) {
    const Edge& edge = cage.edges[e];
    const std::size_t a = static_cast<std::size_t>(edge.a), b = static_cast<std::size_t>(edge.b);
    const Lane3 N = cross(ws.u[a], ws.u[b]);
    const Lane s = dot(N, N).sqrt();
    const Lane c = dot(ws.u[a], ws.u[b]);
    const Lane reach = ws.d[a] * ws.d[b] * s;
    Lane k = 0.5 * (lane_arc_angle(s, c) / s - 1.0);
    for (int l = 0; l < kLanes; ++l) {
      apart[l] = apart[l] || (c[l] < 0.0 && reach[l] < tol * edge.length);
      if (!(s[l] > 0.0)) k[l] = 0.0;  // (0/0 there)
    }
    ws.edge_n[e] = N;
    ws.edge_m[e] = scaled(k, N);
  }
  for (const Face& f : cage.faces) {
    if (f.degenerate) continue;
    const std::size_t v0 = static_cast<std::size_t>(f.v[0]);
    const std::size_t v1 = static_cast<std::size_t>(f.v[1]);
    const std::size_t v2 = static_cast<std::size_t>(f.v[2]);
    const Lane ah = (f.normal.x() * x.x + f.normal.y() * x.y + f.normal.z() * x.z - f.offset).abs();
    const Lane lift = kLiftRatio * ws.d[v0].min(ws.d[v1]).min(ws.d[v2]);
    for (int l = 0; l < kLanes; ++l) apart[l] = apart[l] || ah[l] <= tol || ah[l] < lift[l];
    const std::size_t e0 = static_cast<std::size_t>(f.e[0]);
    const std::size_t e1 = static_cast<std::size_t>(f.e[1]);
    const std::size_t e2 = static_cast<std::size_t>(f.e[2]);
    const Lane3 c = cross(minus(ws.u[v1], ws.u[v0]), minus(ws.u[v2], ws.u[v0]));
    const Lane3 m{0.5 * c.x + f.sign[0] * ws.edge_m[e0].x + f.sign[1] * ws.edge_m[e1].x + f.sign[2] * ws.edge_m[e2].x,
                  0.5 * c.y + f.sign[0] * ws.edge_m[e0].y + f.sign[1] * ws.edge_m[e1].y + f.sign[2] * ws.edge_m[e2].y,
                  0.5 * c.z + f.sign[0] * ws.edge_m[e0].z + f.sign[1] * ws.edge_m[e1].z + f.sign[2] * ws.edge_m[e2].z};
    const Lane3 N0 = scaled(Lane::Constant(f.sign[0]), ws.edge_n[e0]);
    const Lane3 N1 = scaled(Lane::Constant(f.sign[1]), ws.edge_n[e1]);
    const Lane3 N2 = scaled(Lane::Constant(f.sign[2]), ws.edge_n[e2]);
    const Lane det = dot(ws.u[v0], N0);
    Lane inv_det = det.inverse();
    for (int l = 0; l < kLanes; ++l)
      if (det[l] == 0.0) inv_det[l] = 0.0;  // adds nothing, as point_weights skips it
    const Lane w0 = dot(m, N0) * inv_det * ws.inv_d[v0];
    const Lane w1 = dot(m, N1) * inv_det * ws.inv_d[v1];
    const Lane w2 = dot(m, N2) * inv_det * ws.inv_d[v2];
    for (int l = 0; l < kLanes; ++l) {
      rows[static_cast<std::size_t>(l)][v0] += w0[l];
      rows[static_cast<std::size_t>(l)][v1] += w1[l];
      rows[static_cast<std::size_t>(l)][v2] += w2[l];
    }
  }
  return apart;
}

// The weights of points [begin, end) of P into the first end - begin rows
// of rows (row-major, #V columns), batch by batch, boundary cases alone.
template <typename Rows>
void chunk_weights(const Cage& cage, MatrixCRef P, Index begin, Index end, Workspace& ws, LaneWorkspace& lws,
                   Rows& rows, std::vector<PointStatus>& status) {
  const std::size_t nv = cage.vertices.size();
  std::vector<double> spare(nv);
  for (Index i0 = begin; i0 < end; i0 += kLanes) {
    // A short last batch repeats its last point into a spare row.
    Lane3 x;
    std::array<double*, kLanes> row{};
    for (int l = 0; l < kLanes; ++l) {
      const Index i = std::min(i0 + l, end - 1);
      x.x[l] = P(i, 0);
      x.y[l] = P(i, 1);
      x.z[l] = P(i, 2);
      row[static_cast<std::size_t>(l)] = i0 + l < end ? rows.row(i0 + l - begin).data() : spare.data();
      std::fill(row[static_cast<std::size_t>(l)], row[static_cast<std::size_t>(l)] + nv, 0.0);
    }
    const LaneMask apart = lane_weights(cage, x, lws, row);
    for (int l = 0; l < kLanes && i0 + l < end; ++l) {
      const Index i = i0 + l;
      double* r = row[static_cast<std::size_t>(l)];
      status[static_cast<std::size_t>(i)] =
          apart[l] ? point_weights(cage, P.row(i).transpose(), ws, r) : normalise(r, nv);
    }
  }
}

void validate(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P, const MvcOptions& options) {
  internal::check_cage_and_points(C, CF, P, "mean_value_coordinates");
  if (!(options.epsilon >= 0.0) || !std::isfinite(options.epsilon))
    throw InvalidInputError("mean_value_coordinates: epsilon must be finite and >= 0");
}

}  // namespace

Eigen::MatrixXd mean_value_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                       const MvcOptions& options) {
  validate(C, CF, P, options);
  const Cage cage = build_cage(C, CF, options.epsilon);
  const Index np = P.rows();
  const Index nv = C.rows();
  Eigen::MatrixXd W(np, nv);
  std::vector<PointStatus> status(static_cast<std::size_t>(np), PointStatus::ok);

  // Chunks of points share one workspace; slabs of chunks run between
  // progress reports, which are made on the calling thread only.
  constexpr Index kChunk = 16;
  const Index chunks = (np + kChunk - 1) / kChunk;
  const Index slabs = options.progress ? std::min<Index>(chunks, 50) : (chunks > 0 ? 1 : 0);
  for (Index slab = 0; slab < slabs; ++slab) {
    const Index first = chunks * slab / slabs, last = chunks * (slab + 1) / slabs;
    internal::parallel_for(last - first, [&](std::ptrdiff_t c) {
      Workspace ws(cage);
      LaneWorkspace lws(cage);
      // Rows are gathered row-major, then copied as one block: writing each
      // row straight into the column-major W touches #V cache lines per point.
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows(kChunk, nv);
      const Index begin = (first + c) * kChunk, end = std::min(np, begin + kChunk);
      chunk_weights(cage, P, begin, end, ws, lws, rows, status);
      W.middleRows(begin, end - begin) = rows.topRows(end - begin);
    });
    internal::report_progress(options.progress, "mean value coordinates", static_cast<double>(last) / chunks,
                              "mean_value_coordinates");
  }
  for (Index i = 0; i < np; ++i)
    if (status[static_cast<std::size_t>(i)] != PointStatus::ok)
      throw InvalidInputError("mean_value_coordinates: the weights of point " + std::to_string(i) +
                              " do not sum to a finite non-zero value (is the cage closed?)");
  return W;
}

}  // namespace cager
