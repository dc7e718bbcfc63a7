// Green coordinates in closed form.
//
// For a point p and a face with vertices v_0, v_1, v_2 (a_l = v_l - p, unit
// outward normal n, twice the area 2A), every integral reduces to two kinds of
// exact pieces (Lipman et al. 2008 evaluate the same integrals with their
// GCTriInt routine; this is the edge form of the boundary-element
// literature, which needs neither arccos nor a division by the distance to the
// plane, and so stays accurate near faces and edges):
//   - the signed solid angle Ω of the face seen from p (van Oosterom and
//     Strackee 1983), Ω = ∫ (ξ - p)·n / |ξ - p|^3 dσ;
//   - the edge integrals L_e = ∫_e dσ / |ξ - p| = log((|a|+|b|+ℓ) / (|a|+|b|-ℓ)).
// With m_e the in-plane outward normal of edge e:
//   ∫ 1/|ξ - p| dσ       = Σ_e (a_e·m_e) L_e - h Ω,   h = a_0·n (h Ω >= 0);
//   w = ∫ (ξ - p)/|ξ - p|^3 dσ = Ω n - Σ_e m_e L_e     (divergence theorem in the plane).
// Since ξ - p = Σ_l Γ_l(ξ) a_l on the face, w = Σ_l c_l a_l with
// c_l = ∫ Γ_l / |ξ - p|^3 dσ, and the double layer is φ_l = h c_l / 4π. Solving
// for c_l with the dual basis (a_{l+1} × a_{l+2}) / det, det = a_0·(a_1 × a_2) = 2A h,
// the h cancels: φ_l = (a_{l+1} × a_{l+2})·w / (4π 2A).

#include <cager/coordinates/green.hpp>

#include <cager/errors.hpp>
#include <cager/mesh.hpp>

#include "internal/checks.hpp"
#include "internal/parallel.hpp"
#include "internal/progress.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace cager {
namespace {

// What the per-point loop needs of the cage, computed once. The edge
// integrals and the cross products a_i x a_j belong to an edge and serve both
// of its faces, so they are computed once per edge and point.
struct Edge {
  int i = 0, j = 0;  // i < j
  double length = 0;
};

struct Face {
  std::array<int, 3> v;
  std::array<int, 3> edge;            // edge id of (v_l, v_{l+1})
  std::array<double, 3> direction;    // +1 if (v_l, v_{l+1}) = (i, j) of that edge, else -1
  Eigen::Vector3d n;                  // unit outward normal
  std::array<Eigen::Vector3d, 3> m;   // in-plane outward normal of edge (v_l, v_{l+1})
  double inv_8pi_area = 0;            // 1 / (4π 2A)
};

struct Cage {
  std::vector<Eigen::Vector3d> X;
  std::vector<Edge> edges;
  std::vector<Face> faces;
};

Cage prepare_cage(MatrixCRef C, IndexMatrixCRef CF) {
  Cage cage;
  cage.X.resize(static_cast<std::size_t>(C.rows()));
  for (Index i = 0; i < C.rows(); ++i) cage.X[static_cast<std::size_t>(i)] = C.row(i).transpose();

  // Unique undirected edges, numbered in sorted order.
  struct HalfEdge {
    int i, j;
    Index face;
    int l;
  };
  std::vector<HalfEdge> half;
  half.reserve(static_cast<std::size_t>(3 * CF.rows()));
  for (Index f = 0; f < CF.rows(); ++f)
    for (int l = 0; l < 3; ++l) {
      const int a = CF(f, l), b = CF(f, (l + 1) % 3);
      half.push_back({std::min(a, b), std::max(a, b), f, l});
    }
  std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.i != y.i ? x.i < y.i : x.j < y.j;
  });

  cage.faces.resize(static_cast<std::size_t>(CF.rows()));
  for (std::size_t k = 0; k < half.size(); ++k) {
    if (k == 0 || half[k].i != half[k - 1].i || half[k].j != half[k - 1].j)
      cage.edges.push_back(
          {half[k].i, half[k].j, (cage.X[static_cast<std::size_t>(half[k].j)] -
                                  cage.X[static_cast<std::size_t>(half[k].i)]).norm()});
    Face& f = cage.faces[static_cast<std::size_t>(half[k].face)];
    f.edge[half[k].l] = static_cast<int>(cage.edges.size()) - 1;
    f.direction[half[k].l] = CF(half[k].face, half[k].l) == half[k].i ? 1.0 : -1.0;
  }

  for (Index j = 0; j < CF.rows(); ++j) {
    Face& f = cage.faces[static_cast<std::size_t>(j)];
    std::array<Eigen::Vector3d, 3> x;
    for (int l = 0; l < 3; ++l) {
      f.v[l] = CF(j, l);
      x[l] = cage.X[static_cast<std::size_t>(f.v[l])];
    }
    const Eigen::Vector3d area_vector = (x[1] - x[0]).cross(x[2] - x[0]);
    const double twice_area = area_vector.norm();
    if (!(twice_area > 1e-300))
      throw InvalidInputError("green_coordinates: face " + std::to_string(j) + " has zero area");
    f.n = area_vector / twice_area;
    for (int l = 0; l < 3; ++l) f.m[l] = (x[(l + 1) % 3] - x[l]).normalized().cross(f.n);
    f.inv_8pi_area = 1.0 / (4.0 * std::numbers::pi * twice_area);
  }
  return cage;
}

// Per-point values of vertices and edges, reused across the points of a block.
struct Scratch {
  std::vector<Eigen::Vector3d> a;      // v - p per vertex
  std::vector<double> la;              // |v - p|
  std::vector<Eigen::Vector3d> cross;  // a_i x a_j per edge
  std::vector<double> dot;             // a_i . a_j per edge
  std::vector<double> integral;        // L_e per edge

  explicit Scratch(const Cage& cage)
      : a(cage.X.size()),
        la(cage.X.size()),
        cross(cage.edges.size()),
        dot(cage.edges.size()),
        integral(cage.edges.size()) {}
};

// Writes the row of point p: phi into row[0, #V), psi into row[#V, #V + #T).
void point_row(const Cage& cage, const Eigen::Vector3d& p, Scratch& s, double* row) {
  constexpr double kInv4Pi = 1.0 / (4.0 * std::numbers::pi);
  // Keeps the logarithm finite for a point on an edge; the terms it
  // multiplies vanish there.
  constexpr double kTiny = std::numeric_limits<double>::min();
  const std::size_t nv = cage.X.size();
  for (std::size_t v = 0; v < nv; ++v) {
    s.a[v] = cage.X[v] - p;
    s.la[v] = s.a[v].norm();
    row[v] = 0.0;
  }
  for (std::size_t e = 0; e < cage.edges.size(); ++e) {
    const auto i = static_cast<std::size_t>(cage.edges[e].i);
    const auto j = static_cast<std::size_t>(cage.edges[e].j);
    s.cross[e] = s.a[i].cross(s.a[j]);
    s.dot[e] = s.a[i].dot(s.a[j]);
    // |a| + |b| - ℓ = 2 (|a||b| + a·b) / (|a| + |b| + ℓ): no cancellation
    // when p is far from the edge.
    const double sum = s.la[i] + s.la[j] + cage.edges[e].length;
    const double gap = std::max(2.0 * (s.la[i] * s.la[j] + s.dot[e]), kTiny);
    s.integral[e] = std::log(sum * sum / gap);
  }
  for (std::size_t j = 0; j < cage.faces.size(); ++j) {
    const Face& f = cage.faces[j];
    const auto v0 = static_cast<std::size_t>(f.v[0]), v1 = static_cast<std::size_t>(f.v[1]),
               v2 = static_cast<std::size_t>(f.v[2]);
    const auto e0 = static_cast<std::size_t>(f.edge[0]), e1 = static_cast<std::size_t>(f.edge[1]),
               e2 = static_cast<std::size_t>(f.edge[2]);
    // dual_l = a_{l+1} x a_{l+2}, the cross product of the edge opposite v_l.
    const Eigen::Vector3d dual0 = f.direction[1] * s.cross[e1];
    const Eigen::Vector3d dual1 = f.direction[2] * s.cross[e2];
    const Eigen::Vector3d dual2 = f.direction[0] * s.cross[e0];

    const double det = s.a[v0].dot(dual0);
    const double denom = s.la[v0] * s.la[v1] * s.la[v2] + s.dot[e0] * s.la[v2] +
                         s.dot[e1] * s.la[v0] + s.dot[e2] * s.la[v1];
    const double omega = 2.0 * std::atan2(det, denom);

    const double L0 = s.integral[e0], L1 = s.integral[e1], L2 = s.integral[e2];
    const double single_layer = s.a[v0].dot(f.m[0]) * L0 + s.a[v1].dot(f.m[1]) * L1 +
                                s.a[v2].dot(f.m[2]) * L2 - s.a[v0].dot(f.n) * omega;
    row[nv + j] = kInv4Pi * single_layer;

    const Eigen::Vector3d w = omega * f.n - L0 * f.m[0] - L1 * f.m[1] - L2 * f.m[2];
    row[v0] += dual0.dot(w) * f.inv_8pi_area;
    row[v1] += dual1.dot(w) * f.inv_8pi_area;
    row[v2] += dual2.dot(w) * f.inv_8pi_area;
  }
}

}  // namespace

Eigen::MatrixXd unit_face_normals(MatrixCRef C, IndexMatrixCRef CF) {
  if (C.cols() != 3 || CF.cols() != 3)
    throw InvalidInputError("unit_face_normals: C and CF must have 3 columns");
  if (CF.size() > 0 && (CF.minCoeff() < 0 || CF.maxCoeff() >= C.rows()))
    throw InvalidInputError("unit_face_normals: face index out of range");
  Eigen::MatrixXd N(CF.rows(), 3);
  for (Index j = 0; j < CF.rows(); ++j) {
    const Eigen::Vector3d x0 = C.row(CF(j, 0)).transpose();
    const Eigen::Vector3d e1 = C.row(CF(j, 1)).transpose() - x0;
    const Eigen::Vector3d e2 = C.row(CF(j, 2)).transpose() - x0;
    const Eigen::Vector3d area_vector = e1.cross(e2);
    const double norm = area_vector.norm();
    if (!(norm > 1e-300))
      throw InvalidInputError("unit_face_normals: face " + std::to_string(j) + " has zero area");
    N.row(j) = (area_vector / norm).transpose();
  }
  return N;
}

Eigen::MatrixXd green_face_vectors(MatrixCRef C_R, IndexMatrixCRef CF, MatrixCRef C) {
  if (C.rows() != C_R.rows() || C.cols() != 3 || C_R.cols() != 3)
    throw InvalidInputError("green_face_vectors: the deformed cage is " + std::to_string(C.rows()) + " by " +
                            std::to_string(C.cols()) + ", the reference " + std::to_string(C_R.rows()) + " by " +
                            std::to_string(C_R.cols()));
  if (!C.allFinite()) throw InvalidInputError("green_face_vectors: the deformed cage must be finite");
  Eigen::MatrixXd N = unit_face_normals(C, CF);  // checks CF and the deformed areas
  for (Index j = 0; j < CF.rows(); ++j) {
    const Eigen::Vector3d x0 = C_R.row(CF(j, 0)).transpose(), y0 = C.row(CF(j, 0)).transpose();
    const Eigen::Vector3d u = C_R.row(CF(j, 1)).transpose() - x0, v = C_R.row(CF(j, 2)).transpose() - x0;
    const Eigen::Vector3d du = C.row(CF(j, 1)).transpose() - y0, dv = C.row(CF(j, 2)).transpose() - y0;
    const double twice_area = u.cross(v).norm();
    if (!(twice_area > 1e-300))
      throw InvalidInputError("green_face_vectors: reference face " + std::to_string(j) + " has zero area");
    // Lipman et al.'s s_j, with sqrt(8) area = sqrt(2) * twice_area. The
    // radicand is ||u' v^T - v' u^T||_F^2, so >= 0 but for round-off.
    const double radicand = du.squaredNorm() * v.squaredNorm() - 2.0 * du.dot(dv) * u.dot(v) +
                            dv.squaredNorm() * u.squaredNorm();
    N.row(j) *= std::sqrt(std::max(radicand, 0.0)) / (std::numbers::sqrt2 * twice_area);
  }
  return N;
}

Eigen::MatrixXd green_unknowns(MatrixCRef C_R, IndexMatrixCRef CF, MatrixCRef cages) {
  const Index nv = C_R.rows(), nt = CF.rows();
  if (cages.rows() != nv || cages.cols() % 3 != 0)
    throw InvalidInputError("green_unknowns: cage frames are " + std::to_string(cages.rows()) + " by " +
                            std::to_string(cages.cols()) + ", expected " + std::to_string(nv) +
                            " (cage vertices) by 3T");
  const Index T = cages.cols() / 3;
  Eigen::MatrixXd U(nv + nt, 3 * T);
  U.topRows(nv) = cages;
  for (Index t = 0; t < T; ++t)
    U.block(nv, 3 * t, nt, 3) = green_face_vectors(C_R, CF, cages.middleCols(3 * t, 3));
  return U;
}

Eigen::MatrixXd green_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                  const GreenOptions& options) {
  internal::check_cage_and_points(C, CF, P, "green_coordinates");
  const Cage cage = prepare_cage(C, CF);
  const Index m = C.rows() + CF.rows();
  Eigen::MatrixXd G(P.rows(), m);

  // Points in chunks so that progress is reported (and cancellation honoured)
  // from the calling thread only; each chunk in blocks that share scratch.
  constexpr Index kChunk = 1024;
  constexpr Index kBlock = 16;
  for (Index begin = 0; begin < P.rows(); begin += kChunk) {
    const Index end = std::min(P.rows(), begin + kChunk);
    const Index blocks = (end - begin + kBlock - 1) / kBlock;
    internal::parallel_for(blocks, [&](std::ptrdiff_t b) {
      Scratch scratch(cage);
      std::vector<double> row(static_cast<std::size_t>(m));
      const Index first = begin + static_cast<Index>(b) * kBlock;
      for (Index i = first; i < std::min(end, first + kBlock); ++i) {
        point_row(cage, P.row(i).transpose(), scratch, row.data());
        for (Index c = 0; c < m; ++c) G(i, c) = row[static_cast<std::size_t>(c)];
      }
    });
    internal::report_progress(options.progress, "green coordinates", static_cast<double>(end) / P.rows(),
                              "green_coordinates");
  }
  return G;
}

}  // namespace cager
