// Harmonic coordinates on a regular grid (Joshi et al. 2007), with the
// symmetric cut-cell discretisation of Gibou et al. 2002.
//
// Stages:
//   1. grid: the cage's box plus a margin, cubic cells of side h;
//   2. surface crossings of every grid line along x, y and z, found by
//      rasterising each triangle onto the lines with a watertight rule (shared
//      edges and vertices count for exactly one triangle), so the inside test
//      by signed crossing count along x is exact up to round-off in t;
//   3. assembly: at an interior node, each of the 6 grid edges either reaches
//      an interior neighbour (coefficient -1) or is cut by the surface at a
//      fraction theta of the edge; the cut edge contributes 1/theta to the
//      diagonal and hat(crossing)/theta to the right-hand sides. Linear
//      functions satisfy these equations exactly, the matrix is a symmetric
//      M-matrix, and the discrete solution is second-order accurate;
//   4. one sparse Cholesky factorisation, all #V right-hand sides solved from
//      it in blocks;
//   5. trilinear interpolation at the points; grid nodes outside the cage take
//      the hat functions at their closest cage point.

#include <cager/coordinates/harmonic.hpp>

#include <cager/errors.hpp>
#include <cager/mesh.hpp>

#include "internal/checks.hpp"
#include "internal/closest_point.hpp"
#include "internal/parallel.hpp"
#include "internal/progress.hpp"
#include <cager/timer.hpp>

#include <Eigen/CholmodSupport>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace cager {
namespace {


void report(const ProgressCallback& progress, double fraction) {
  internal::report_progress(progress, "harmonic coordinates", fraction, "harmonic_coordinates");
}

void check_inputs(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P, const HarmonicOptions& options) {
  internal::check_cage_and_points(C, CF, P, "harmonic_coordinates");
  if (options.resolution < 4 || options.resolution > 4096)
    throw InvalidInputError("harmonic_coordinates: resolution must be in [4, 4096], got " +
                            std::to_string(options.resolution));
  if (options.block_size < 1)
    throw InvalidInputError("harmonic_coordinates: block_size must be positive");
}

struct Grid {
  Eigen::Vector3d origin;
  double h = 0;
  std::array<Index, 3> n{};  // nodes per axis

  Index node(Index i, Index j, Index k) const { return i + n[0] * (j + n[1] * k); }
  Index nodes() const { return n[0] * n[1] * n[2]; }
  // The lines parallel to `axis` are numbered by their indices along the two
  // other axes, (axis + 1) % 3 first.
  Index lines(int axis) const { return n[(axis + 1) % 3] * n[(axis + 2) % 3]; }
  Index line(int axis, const std::array<Index, 3>& idx) const {
    return idx[(axis + 1) % 3] + n[(axis + 1) % 3] * idx[(axis + 2) % 3];
  }
};

Grid make_grid(MatrixCRef C, int resolution) {
  const Eigen::Vector3d lo = C.colwise().minCoeff().transpose();
  const Eigen::Vector3d hi = C.colwise().maxCoeff().transpose();
  const Eigen::Vector3d side = hi - lo;
  Grid grid;
  grid.h = side.maxCoeff() / resolution;
  if (!(grid.h > 0)) throw InvalidInputError("harmonic_coordinates: the cage has no extent");
  for (int a = 0; a < 3; ++a) {
    // A margin of at least one cell on each side, so that every interior node
    // has its 6 neighbours in the grid; 3 cells in all rather than 2 keep the
    // nodes half a cell off the faces of a box-shaped cage along its longest
    // side, where a centred grid would put a row of nodes on each face.
    const Index cells = static_cast<Index>(std::ceil(side[a] / grid.h - 1e-9)) + 3;
    grid.n[a] = cells + 1;
    grid.origin[a] = 0.5 * (lo[a] + hi[a]) - 0.5 * grid.h * static_cast<double>(cells);
  }
  return grid;
}

// Where a grid line meets the cage.
struct Crossing {
  double t = 0;                    // position along the line, in cells from the origin
  int face = 0;
  std::array<double, 3> bary{};    // barycentric coordinates on the face
  int sign = 0;                    // +1 where the line leaves the cage going up the axis
};

using LineCrossings = std::vector<std::vector<Crossing>>;

// 2D orientation of q against the edge a -> b.
double orient(double au, double av, double bu, double bv, double qu, double qv) {
  return (bu - au) * (qv - av) - (bv - av) * (qu - au);
}

// Crossings of every grid line parallel to `axis`, sorted along each line.
// Xg holds the cage vertices in grid units (node (i, j, k) sits at (i, j, k)).
LineCrossings line_crossings(const Grid& grid, const std::vector<Eigen::Vector3d>& Xg,
                             IndexMatrixCRef CF, int axis) {
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;
  LineCrossings lines(static_cast<std::size_t>(grid.lines(axis)));
  for (Index f = 0; f < CF.rows(); ++f) {
    const int v[3] = {CF(f, 0), CF(f, 1), CF(f, 2)};
    const Eigen::Vector3d* x[3] = {&Xg[static_cast<std::size_t>(v[0])],
                                   &Xg[static_cast<std::size_t>(v[1])],
                                   &Xg[static_cast<std::size_t>(v[2])]};
    const double area = orient((*x[0])[b], (*x[0])[c], (*x[1])[b], (*x[1])[c], (*x[2])[b],
                               (*x[2])[c]);
    if (area == 0) continue;  // parallel to the lines: its neighbours count the crossings
    const double flip = area > 0 ? 1.0 : -1.0;
    const double umin = std::min({(*x[0])[b], (*x[1])[b], (*x[2])[b]});
    const double umax = std::max({(*x[0])[b], (*x[1])[b], (*x[2])[b]});
    const double vmin = std::min({(*x[0])[c], (*x[1])[c], (*x[2])[c]});
    const double vmax = std::max({(*x[0])[c], (*x[1])[c], (*x[2])[c]});
    const Index i0 = std::max<Index>(0, static_cast<Index>(std::ceil(umin)));
    const Index i1 = std::min<Index>(grid.n[b] - 1, static_cast<Index>(std::floor(umax)));
    const Index j0 = std::max<Index>(0, static_cast<Index>(std::ceil(vmin)));
    const Index j1 = std::min<Index>(grid.n[c] - 1, static_cast<Index>(std::floor(vmax)));
    for (Index j = j0; j <= j1; ++j)
      for (Index i = i0; i <= i1; ++i) {
        const double qu = static_cast<double>(i), qv = static_cast<double>(j);
        // Edge l runs from v_l to v_{l+1}; its function is evaluated with the
        // endpoints in index order so that the two faces of an edge get
        // exactly opposite values, and a zero is given to exactly one of them
        // (the top-left rule of rasterisers): no double or missed crossing.
        double e[3];
        bool inside = true;
        for (int l = 0; l < 3 && inside; ++l) {
          const int p = l, q = (l + 1) % 3;
          const bool ordered = v[p] < v[q];
          const Eigen::Vector3d& s = ordered ? *x[p] : *x[q];
          const Eigen::Vector3d& t = ordered ? *x[q] : *x[p];
          const double sign = (ordered ? 1.0 : -1.0) * flip;
          e[l] = sign * orient(s[b], s[c], t[b], t[c], qu, qv);
          const double du = sign * (t[b] - s[b]), dv = sign * (t[c] - s[c]);
          inside = e[l] > 0 || (e[l] == 0 && (dv < 0 || (dv == 0 && du > 0)));
        }
        if (!inside) continue;
        const double total = e[0] + e[1] + e[2];
        if (!(total > 0)) continue;
        Crossing crossing;
        // The weight of v_l is the function of the edge opposite it.
        crossing.bary = {e[1] / total, e[2] / total, e[0] / total};
        crossing.t = crossing.bary[0] * (*x[0])[axis] + crossing.bary[1] * (*x[1])[axis] +
                     crossing.bary[2] * (*x[2])[axis];
        crossing.face = static_cast<int>(f);
        crossing.sign = area > 0 ? 1 : -1;
        lines[static_cast<std::size_t>(i + grid.n[b] * j)].push_back(crossing);
      }
  }
  for (auto& line : lines)
    std::sort(line.begin(), line.end(),
              [](const Crossing& p, const Crossing& q) { return p.t < q.t; });
  return lines;
}

// The hat functions of the cage at its closest point to p: 3 (vertex, weight) pairs.
using Hat = internal::ClosestCagePoint;

// Below this fraction of a cell, a cut edge pins its node to the crossing's
// value; it only bounds the diagonal (1/theta), the equations stay exact.
constexpr double kMinTheta = 1e-9;

/// Stages 1-2: the crossings of every grid line with the cage, per axis.
std::array<LineCrossings, 3> grid_crossings(const Grid& grid, MatrixCRef C, IndexMatrixCRef CF) {
  std::vector<Eigen::Vector3d> Xg(static_cast<std::size_t>(C.rows()));
  for (Index i = 0; i < C.rows(); ++i)
    Xg[static_cast<std::size_t>(i)] = (C.row(i).transpose() - grid.origin) / grid.h;
  std::array<LineCrossings, 3> crossings;
  for (int axis = 0; axis < 3; ++axis) crossings[axis] = line_crossings(grid, Xg, CF, axis);
  return crossings;
}

constexpr Index kOutside = -1;

/// The unknowns of the grid: the row of each node inside the cage, in node
/// order, kOutside for the others.
struct InteriorNodes {
  std::vector<Index> unknown;  // per node
  Index count = 0;
};

/// A node is inside when the signed count of crossings beyond it along +x
/// (the winding number of the cage along that ray) is not zero.
InteriorNodes number_interior_nodes(const Grid& grid, const LineCrossings& x_lines) {
  InteriorNodes nodes;
  nodes.unknown.assign(static_cast<std::size_t>(grid.nodes()), kOutside);
  for (Index k = 0; k < grid.n[2]; ++k)
    for (Index j = 0; j < grid.n[1]; ++j) {
      const auto& line = x_lines[static_cast<std::size_t>(grid.line(0, {0, j, k}))];
      int winding = 0;
      std::size_t next = line.size();  // crossings [next, end) lie beyond node i
      for (Index i = grid.n[0] - 1; i >= 0; --i) {
        while (next > 0 && line[next - 1].t > static_cast<double>(i)) winding += line[--next].sign;
        if (winding != 0) nodes.unknown[static_cast<std::size_t>(grid.node(i, j, k))] = nodes.count++;
      }
    }
  // Renumber in node order (the sweep above ran backwards along x).
  Index next = 0;
  for (auto& u : nodes.unknown)
    if (u != kOutside) u = next++;
  return nodes;
}

/// The crossing nearest to the node at x on the grid edge toward its
/// neighbour at x + dir, or null when the edge is not cut.
const Crossing* edge_cut(const std::vector<Crossing>& line, double x, int dir) {
  if (dir > 0) {
    auto it = std::lower_bound(line.begin(), line.end(), x,
                               [](const Crossing& c, double t) { return c.t < t; });
    return it != line.end() && it->t <= x + 1 ? &*it : nullptr;
  }
  auto it = std::upper_bound(line.begin(), line.end(), x,
                             [](double t, const Crossing& c) { return t < c.t; });
  return it != line.begin() && std::prev(it)->t >= x - 1 ? &*std::prev(it) : nullptr;
}

Eigen::Vector3d node_position(const Grid& grid, const std::array<Index, 3>& idx) {
  return grid.origin + grid.h * Eigen::Vector3d(static_cast<double>(idx[0]), static_cast<double>(idx[1]),
                                                static_cast<double>(idx[2]));
}

/// Stage 3: the grid Laplacian A on the interior nodes and the right-hand
/// sides B (one column per cage vertex) that the cut edges bring.
struct Laplacian {
  Eigen::SparseMatrix<double> A, B;
  Index cut_edges = 0;
};

Laplacian assemble(const Grid& grid, const std::array<LineCrossings, 3>& crossings, const InteriorNodes& nodes,
                   const internal::ClosestPoint& closest, IndexMatrixCRef CF, Index nv) {
  std::vector<Eigen::Triplet<double>> a_entries, b_entries;
  a_entries.reserve(static_cast<std::size_t>(7 * nodes.count));
  Laplacian out;
  for (Index k = 0; k < grid.n[2]; ++k)
    for (Index j = 0; j < grid.n[1]; ++j)
      for (Index i = 0; i < grid.n[0]; ++i) {
        const Index row = nodes.unknown[static_cast<std::size_t>(grid.node(i, j, k))];
        if (row == kOutside) continue;
        const std::array<Index, 3> idx = {i, j, k};
        double diagonal = 0;
        for (int axis = 0; axis < 3; ++axis) {
          const auto& line = crossings[axis][static_cast<std::size_t>(grid.line(axis, idx))];
          const double x = static_cast<double>(idx[axis]);
          for (int dir : {-1, 1}) {
            const Crossing* cut = edge_cut(line, x, dir);
            std::array<Index, 3> nb = idx;
            nb[axis] += dir;
            const Index neighbour = nodes.unknown[static_cast<std::size_t>(grid.node(nb[0], nb[1], nb[2]))];
            if (cut != nullptr) {
              const double theta = std::max(kMinTheta, std::abs(cut->t - x));
              diagonal += 1.0 / theta;
              for (int l = 0; l < 3; ++l)
                if (cut->bary[l] != 0) b_entries.emplace_back(row, CF(cut->face, l), cut->bary[l] / theta);
              ++out.cut_edges;
            } else if (neighbour != kOutside) {
              diagonal += 1.0;
              a_entries.emplace_back(row, neighbour, -1.0);
            } else {
              // The inside test and the crossings disagree (a crossing lost to
              // round-off at a grazing edge): the surface is taken at the
              // neighbour, with the hat functions at its closest cage point.
              const Hat hat = closest.of(node_position(grid, nb));
              diagonal += 1.0;
              for (int l = 0; l < 3; ++l)
                if (hat.weight[l] != 0) b_entries.emplace_back(row, hat.vertex[l], hat.weight[l]);
              ++out.cut_edges;
            }
          }
        }
        a_entries.emplace_back(row, row, diagonal);
      }
  out.A.resize(nodes.count, nodes.count);
  out.B.resize(nodes.count, nv);
  out.A.setFromTriplets(a_entries.begin(), a_entries.end());
  out.B.setFromTriplets(b_entries.begin(), b_entries.end());
  return out;
}

/// Trilinear weights of the points on the grid nodes: S on the unknowns, and
/// the entries that wait for hat functions (nodes outside the cage, points
/// beyond the grid).
struct PointWeights {
  std::vector<Eigen::Triplet<double>> s_entries;
  std::vector<Eigen::Triplet<double>> e_entries;  // column -1 - i: the node outside_nodes[i]
  std::vector<Index> outside_nodes;  // outside nodes the points need, with duplicates
  std::vector<Index> far_points;     // points beyond the grid
};

PointWeights trilinear_weights(const Grid& grid, const InteriorNodes& nodes, MatrixCRef P) {
  PointWeights out;
  out.s_entries.reserve(static_cast<std::size_t>(8 * P.rows()));
  for (Index p = 0; p < P.rows(); ++p) {
    const Eigen::Vector3d g = (P.row(p).transpose() - grid.origin) / grid.h;
    std::array<Index, 3> cell;
    std::array<double, 3> frac;
    bool in_grid = true;
    for (int a = 0; a < 3; ++a) {
      const double fl = std::floor(g[a]);
      if (!(fl >= 0 && fl <= static_cast<double>(grid.n[a] - 2))) in_grid = false;
      cell[a] = in_grid ? static_cast<Index>(fl) : 0;
      frac[a] = g[a] - fl;
    }
    if (!in_grid) {
      out.far_points.push_back(p);
      continue;
    }
    for (int corner = 0; corner < 8; ++corner) {
      double w = 1;
      std::array<Index, 3> at = cell;
      for (int a = 0; a < 3; ++a) {
        const bool up = (corner >> a) & 1;
        at[static_cast<std::size_t>(a)] += up;
        w *= up ? frac[a] : 1.0 - frac[a];
      }
      const Index node = grid.node(at[0], at[1], at[2]);
      const Index u = nodes.unknown[static_cast<std::size_t>(node)];
      if (w == 0) continue;
      if (u != kOutside) {
        out.s_entries.emplace_back(p, u, w);
      } else {
        // Resolved by hat_weights, once per distinct node.
        out.outside_nodes.push_back(node);
        out.e_entries.emplace_back(p, -1 - static_cast<Index>(out.outside_nodes.size() - 1), w);
      }
    }
  }
  return out;
}

/// Stage 4, the solves: block by block, each block goes straight into W
/// through S. Fills W, solver_residual and solve_ms; returns the time spent
/// interpolating.
double solve_blocks(const Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>>& solver, const Laplacian& system,
                    const Eigen::SparseMatrix<double>& S, const HarmonicOptions& options, HarmonicResult& result) {
  const Index nv = system.B.cols();
  double interpolation_ms = 0, solve_ms = 0;
  const Index block = std::min(options.block_size, nv);
  for (Index c0 = 0; c0 < nv; c0 += block) {
    const Index bs = std::min(block, nv - c0);
    auto start = Clock::now();
    const Eigen::MatrixXd rhs = system.B.middleCols(c0, bs);
    const Eigen::MatrixXd X = solver.solve(rhs);
    if (solver.info() != Eigen::Success)
      throw SolverError("harmonic_coordinates: the triangular solves failed");
    const Eigen::MatrixXd R = system.A * X - rhs;
    for (Index c = 0; c < bs; ++c) {
      const double scale = std::max(rhs.col(c).cwiseAbs().maxCoeff(), 1e-300);
      result.solver_residual = std::max(result.solver_residual, R.col(c).cwiseAbs().maxCoeff() / scale);
    }
    solve_ms += ms_since(start);
    start = Clock::now();
    result.W.middleCols(c0, bs) = S * X;
    interpolation_ms += ms_since(start);
    report(options.progress, 0.2 + 0.7 * static_cast<double>(c0 + bs) / static_cast<double>(nv));
  }
  result.solve_ms = solve_ms;
  return interpolation_ms;
}

/// Stage 5: the hat functions at the closest cage points of the outside nodes
/// the points touch, and of the points beyond the grid, as a #P by #V matrix.
Eigen::SparseMatrix<double> hat_weights(const Grid& grid, const internal::ClosestPoint& closest, const PointWeights& weights,
                                        MatrixCRef P, Index nv) {
  std::vector<Index> distinct = weights.outside_nodes;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<Hat> node_hat(distinct.size());
  internal::parallel_for(static_cast<std::ptrdiff_t>(distinct.size()), [&](std::ptrdiff_t s) {
    Index node = distinct[static_cast<std::size_t>(s)];
    const Index i = node % grid.n[0];
    node /= grid.n[0];
    const Index j = node % grid.n[1];
    const Index k = node / grid.n[1];
    node_hat[static_cast<std::size_t>(s)] = closest.of(node_position(grid, {i, j, k}));
  });
  const std::vector<Index>& far_points = weights.far_points;
  std::vector<Hat> far_hat(far_points.size());
  internal::parallel_for(static_cast<std::ptrdiff_t>(far_points.size()), [&](std::ptrdiff_t s) {
    far_hat[static_cast<std::size_t>(s)] = closest.of(P.row(far_points[static_cast<std::size_t>(s)]).transpose());
  });
  std::vector<Eigen::Triplet<double>> hat_entries;
  hat_entries.reserve(3 * (weights.e_entries.size() + far_points.size()));
  for (const auto& e : weights.e_entries) {
    const Index node = weights.outside_nodes[static_cast<std::size_t>(-1 - e.col())];
    const auto s = std::lower_bound(distinct.begin(), distinct.end(), node) - distinct.begin();
    const Hat& hat = node_hat[static_cast<std::size_t>(s)];
    for (int l = 0; l < 3; ++l)
      if (hat.weight[l] != 0) hat_entries.emplace_back(e.row(), hat.vertex[l], e.value() * hat.weight[l]);
  }
  for (std::size_t s = 0; s < far_points.size(); ++s)
    for (int l = 0; l < 3; ++l)
      if (far_hat[s].weight[l] != 0)
        hat_entries.emplace_back(far_points[s], far_hat[s].vertex[l], far_hat[s].weight[l]);
  Eigen::SparseMatrix<double> E(P.rows(), nv);
  E.setFromTriplets(hat_entries.begin(), hat_entries.end());
  return E;
}

}  // namespace

HarmonicResult compute_harmonic_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                            const HarmonicOptions& options) {
  check_inputs(C, CF, P, options);
  HarmonicResult result;
  const Index nv = C.rows();

  // 1-2. Grid, crossings and the inside test; 3. assembly; the points' weights.
  auto start = Clock::now();
  const Grid grid = make_grid(C, options.resolution);
  result.grid_size = {static_cast<int>(grid.n[0]), static_cast<int>(grid.n[1]), static_cast<int>(grid.n[2])};
  result.cell_size = grid.h;
  const std::array<LineCrossings, 3> crossings = grid_crossings(grid, C, CF);
  const InteriorNodes nodes = number_interior_nodes(grid, crossings[0]);
  result.interior_nodes = nodes.count;
  if (nodes.count == 0)
    throw InvalidInputError("harmonic_coordinates: no grid node inside the cage (resolution " +
                            std::to_string(options.resolution) + " is too coarse)");
  const internal::ClosestPoint closest(C, CF);
  const Laplacian system = assemble(grid, crossings, nodes, closest, CF, nv);
  result.boundary_crossings = system.cut_edges;
  PointWeights weights = trilinear_weights(grid, nodes, P);
  result.setup_ms = ms_since(start);
  report(options.progress, 0.1);

  // 4. Factorisation. CHOLMOD's supernodal LL^T rather than Eigen's
  // simplicial LDL^T: the #V right-hand sides then go through dense (BLAS 3)
  // triangular solves on the supernodes, which made the solves, the largest
  // stage at the default resolution, about twice as fast, and the
  // factorisation itself a third faster.
  start = Clock::now();
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> solver;
  solver.compute(system.A);
  if (solver.info() != Eigen::Success)
    throw SolverError("harmonic_coordinates: the factorisation of the grid Laplacian failed");
  result.factorisation_ms = ms_since(start);
  report(options.progress, 0.2);

  start = Clock::now();
  Eigen::SparseMatrix<double> S(P.rows(), nodes.count);
  S.setFromTriplets(weights.s_entries.begin(), weights.s_entries.end());
  weights.s_entries = {};
  result.W.setZero(P.rows(), nv);
  double interpolation_ms = ms_since(start);
  interpolation_ms += solve_blocks(solver, system, S, options, result);

  // 5. The hat functions where the grid does not reach.
  start = Clock::now();
  result.W += hat_weights(grid, closest, weights, P, nv);
  result.interpolation_ms = interpolation_ms + ms_since(start);
  report(options.progress, 1.0);
  return result;
}

Eigen::Vector3i harmonic_grid_size(MatrixCRef C, int resolution) {
  if (C.cols() != 3 || C.rows() < 1 || !C.allFinite())
    throw InvalidInputError("harmonic_grid_size: C must be a finite #V by 3 matrix");
  if (resolution < 4 || resolution > 4096)
    throw InvalidInputError("harmonic_grid_size: resolution must be in [4, 4096], got " +
                            std::to_string(resolution));
  const Grid grid = make_grid(C, resolution);
  return {static_cast<int>(grid.n[0]), static_cast<int>(grid.n[1]), static_cast<int>(grid.n[2])};
}

Eigen::MatrixXd harmonic_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                     const HarmonicOptions& options) {
  return compute_harmonic_coordinates(C, CF, P, options).W;
}

}  // namespace cager
