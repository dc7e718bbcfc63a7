// The cage builder's driver: input checks, the offset search, parts, frames
// and the validity checks. The CGAL steps are behind cgal_steps.hpp.

#include <cager/cagegen/cagegen.hpp>
#include <cager/errors.hpp>

#include "cagegen/cgal_steps.hpp"
#include "cagegen/rebuild.hpp"
#include "internal/parallel.hpp"
#include "internal/progress.hpp"
#include <cager/timer.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace cager {
namespace {


/// Union-find with path halving.
class DisjointSets {
 public:
  explicit DisjointSets(Index n) : parent_(static_cast<std::size_t>(n)) {
    std::iota(parent_.begin(), parent_.end(), Index{0});
  }
  Index find(Index i) {
    while (parent_[static_cast<std::size_t>(i)] != i) {
      auto& p = parent_[static_cast<std::size_t>(i)];
      p = parent_[static_cast<std::size_t>(p)];
      i = p;
    }
    return i;
  }
  void unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }

 private:
  std::vector<Index> parent_;
};

/// Label (0..k-1, in order of first vertex) of the part each vertex belongs
/// to; vertices joined by faces share a part. Also returns k.
std::vector<Index> vertex_parts(Index n, IndexMatrixCRef F, Index& count) {
  DisjointSets sets(n);
  for (Index f = 0; f < F.rows(); ++f) {
    sets.unite(F(f, 0), F(f, 1));
    sets.unite(F(f, 0), F(f, 2));
  }
  std::vector<Index> label(static_cast<std::size_t>(n), -1);
  std::vector<Index> root_label(static_cast<std::size_t>(n), -1);
  count = 0;
  for (Index i = 0; i < n; ++i) {
    const Index r = sets.find(i);
    if (root_label[static_cast<std::size_t>(r)] < 0) root_label[static_cast<std::size_t>(r)] = count++;
    label[static_cast<std::size_t>(i)] = root_label[static_cast<std::size_t>(r)];
  }
  return label;
}

bool degenerate_face(MatrixCRef V, int a, int b, int c) {
  if (a == b || b == c || a == c) return true;
  const Eigen::Vector3d pa = V.row(a), pb = V.row(b), pc = V.row(c);
  return !((pb - pa).cross(pc - pa).squaredNorm() > 0);
}

/// Vertices that no non-degenerate face covers: the wrap takes them as points.
Eigen::MatrixXd loose_points(MatrixCRef V, IndexMatrixCRef F) {
  std::vector<char> covered(static_cast<std::size_t>(V.rows()), 0);
  for (Index f = 0; f < F.rows(); ++f)
    if (!degenerate_face(V, F(f, 0), F(f, 1), F(f, 2)))
      for (int c = 0; c < 3; ++c) covered[static_cast<std::size_t>(F(f, c))] = 1;
  std::vector<Index> rows;
  for (Index i = 0; i < V.rows(); ++i)
    if (!covered[static_cast<std::size_t>(i)]) rows.push_back(i);
  Eigen::MatrixXd L(static_cast<Index>(rows.size()), 3);
  for (std::size_t k = 0; k < rows.size(); ++k) L.row(static_cast<Index>(k)) = V.row(rows[k]);
  return L;
}

void require_input(MatrixCRef V, IndexMatrixCRef F, const CageGenOptions& options,
                   const std::string& what) {
  if (V.rows() == 0) throw InvalidInputError(what + ": the input has no points");
  if (V.cols() != 3)
    throw InvalidInputError(what + ": points must be #P by 3, got " + std::to_string(V.cols()) +
                            " columns");
  require_finite(V, what + ": points");
  if (F.rows() > 0 && F.cols() != 3)
    throw InvalidInputError(what + ": faces must be #F by 3, got " + std::to_string(F.cols()) +
                            " columns");
  for (Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (F(f, c) < 0 || F(f, c) >= V.rows())
        throw InvalidInputError(what + ": face " + std::to_string(f) + " references vertex " +
                                std::to_string(F(f, c)) + " of " + std::to_string(V.rows()));
  if (options.target_vertices < 4)
    throw InvalidInputError(what + ": a cage needs at least 4 vertices (target " +
                            std::to_string(options.target_vertices) + ")");
  if (!(options.offset > 0) || !std::isfinite(options.offset))
    throw InvalidInputError(what + ": the offset must be positive");
  if (!(options.resolution > 0) || !std::isfinite(options.resolution))
    throw InvalidInputError(what + ": the resolution must be positive");
  if (options.max_attempts < 1) throw InvalidInputError(what + ": max_attempts must be >= 1");
  if (!(options.offset_growth > 1)) throw InvalidInputError(what + ": offset_growth must be > 1");
}

/// What the builder wraps and what the cage must enclose.
struct WrapInput {
  Eigen::MatrixXd V;             ///< soup vertices (all frames for a sequence)
  Eigen::MatrixXi F;             ///< soup triangles
  Eigen::MatrixXd loose;         ///< points no triangle covers
  std::vector<Index> part;       ///< part label of each soup vertex (separate_parts)
  Index parts = 1;
  Eigen::MatrixXd shape_V;       ///< the reference shape, for its volume
  Eigen::MatrixXi shape_F;
  bool cloud = false;
};

/// The sub-soup of the parts in `members` (faces whose first corner is in one).
Mesh select_parts(const WrapInput& in, const std::vector<Index>& members, Eigen::MatrixXd& loose) {
  std::vector<char> wanted(static_cast<std::size_t>(in.parts), 0);
  for (const Index p : members) wanted[static_cast<std::size_t>(p)] = 1;
  std::vector<int> remap(static_cast<std::size_t>(in.V.rows()), -1);
  Mesh m;
  std::vector<Index> rows;
  for (Index i = 0; i < in.V.rows(); ++i)
    if (wanted[static_cast<std::size_t>(in.part[static_cast<std::size_t>(i)])]) {
      remap[static_cast<std::size_t>(i)] = static_cast<int>(rows.size());
      rows.push_back(i);
    }
  m.V.resize(static_cast<Index>(rows.size()), 3);
  for (std::size_t k = 0; k < rows.size(); ++k) m.V.row(static_cast<Index>(k)) = in.V.row(rows[k]);
  std::vector<Eigen::Vector3i> faces;
  for (Index f = 0; f < in.F.rows(); ++f)
    if (remap[static_cast<std::size_t>(in.F(f, 0))] >= 0)
      faces.emplace_back(remap[static_cast<std::size_t>(in.F(f, 0))],
                         remap[static_cast<std::size_t>(in.F(f, 1))],
                         remap[static_cast<std::size_t>(in.F(f, 2))]);
  m.F.resize(static_cast<Index>(faces.size()), 3);
  for (std::size_t k = 0; k < faces.size(); ++k) m.F.row(static_cast<Index>(k)) = faces[k].transpose();
  loose = loose_points(m.V, m.F);
  return m;
}

/// Wraps each part on its own; parts whose wraps overlap (cross or nest) are
/// wrapped together, until the shells are disjoint.
Mesh wrap_parts(const WrapInput& in, double alpha, double offset) {
  std::vector<std::vector<Index>> groups(static_cast<std::size_t>(in.parts));
  for (Index p = 0; p < in.parts; ++p) groups[static_cast<std::size_t>(p)] = {p};
  std::vector<Mesh> wraps;
  const auto wrap_group = [&](const std::vector<Index>& members) {
    Eigen::MatrixXd loose;
    const Mesh soup = select_parts(in, members, loose);
    return internal::alpha_wrap(soup.V, soup.F, loose, alpha, offset);
  };
  for (const auto& g : groups) wraps.push_back(wrap_group(g));
  for (;;) {
    const Index k = static_cast<Index>(groups.size());
    std::vector<Eigen::Vector3d> lo, hi;
    for (const Mesh& w : wraps) {
      lo.emplace_back(w.V.colwise().minCoeff().transpose());
      hi.emplace_back(w.V.colwise().maxCoeff().transpose());
    }
    DisjointSets sets(k);
    bool merged = false;
    for (Index i = 0; i < k; ++i)
      for (Index j = i + 1; j < k; ++j) {
        const auto a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(j);
        if ((lo[a].array() > hi[b].array()).any() || (lo[b].array() > hi[a].array()).any())
          continue;
        if (internal::closed_meshes_overlap(wraps[a], wraps[b])) {
          sets.unite(i, j);
          merged = true;
        }
      }
    if (!merged) break;
    std::map<Index, std::vector<Index>> by_root;
    for (Index i = 0; i < k; ++i) by_root[sets.find(i)].push_back(i);
    std::vector<std::vector<Index>> next_groups;
    std::vector<Mesh> next_wraps;
    for (const auto& [root, members] : by_root) {
      if (members.size() == 1) {
        next_groups.push_back(groups[static_cast<std::size_t>(members[0])]);
        next_wraps.push_back(std::move(wraps[static_cast<std::size_t>(members[0])]));
        continue;
      }
      std::vector<Index> parts;
      for (const Index m : members)
        parts.insert(parts.end(), groups[static_cast<std::size_t>(m)].begin(),
                     groups[static_cast<std::size_t>(m)].end());
      next_wraps.push_back(wrap_group(parts));
      next_groups.push_back(std::move(parts));
    }
    groups = std::move(next_groups);
    wraps = std::move(next_wraps);
  }
  return concatenate(wraps);
}

/// Cell centres of a regular grid of about `samples` cells over the cage's
/// bounding box that lie inside the cage; `cell` receives the cell volume.
Eigen::MatrixXd grid_inside(MatrixCRef C, IndexMatrixCRef CF, Index samples, double& cell) {
  const Eigen::RowVector3d lo = C.colwise().minCoeff(), hi = C.colwise().maxCoeff();
  const Eigen::RowVector3d size = hi - lo;
  const double h = std::cbrt(size.prod() / static_cast<double>(samples));
  cell = h * h * h;
  const Eigen::Array3i n = (size.array() / h).ceil().cast<int>().max(1).transpose();
  Eigen::MatrixXd grid(static_cast<Index>(n.prod()), 3);
  Index k = 0;
  for (int i = 0; i < n(0); ++i)
    for (int j = 0; j < n(1); ++j)
      for (int l = 0; l < n(2); ++l)
        grid.row(k++) = lo + h * Eigen::RowVector3d(i + 0.5, j + 0.5, l + 0.5);
  const Eigen::VectorXd w = winding_numbers(C, CF, grid);
  std::vector<Index> rows;
  for (Index i = 0; i < grid.rows(); ++i)
    if (w(i) > 0.5) rows.push_back(i);
  Eigen::MatrixXd inside(static_cast<Index>(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i) inside.row(static_cast<Index>(i)) = grid.row(rows[i]);
  return inside;
}

/// For each query point, whether some point of P lies within `radius`
/// (a uniform hash grid with cells of that size: 27 cells per query).
std::vector<char> near_points(MatrixCRef P, MatrixCRef Q, double radius) {
  const Eigen::RowVector3d lo = P.colwise().minCoeff();
  const auto key = [&](const Eigen::RowVector3d& x, int di, int dj, int dk) {
    const Eigen::Array3d c = ((x - lo).array() / radius).floor();
    const auto i = static_cast<std::int64_t>(c(0)) + di + (1 << 20);
    const auto j = static_cast<std::int64_t>(c(1)) + dj + (1 << 20);
    const auto k = static_cast<std::int64_t>(c(2)) + dk + (1 << 20);
    return (i << 42) | (j << 21) | k;
  };
  std::unordered_map<std::int64_t, std::vector<Index>> cells;
  for (Index i = 0; i < P.rows(); ++i) cells[key(P.row(i), 0, 0, 0)].push_back(i);
  std::vector<char> near(static_cast<std::size_t>(Q.rows()), 0);
  const double r2 = radius * radius;
  internal::parallel_for(Q.rows(), [&](std::ptrdiff_t q) {
    const Eigen::RowVector3d x = Q.row(q);
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const auto it = cells.find(key(x, di, dj, dk));
          if (it == cells.end()) continue;
          for (const Index i : it->second)
            if ((P.row(i) - x).squaredNorm() <= r2) {
              near[static_cast<std::size_t>(q)] = 1;
              return;
            }
        }
  });
  return near;
}

void report(const CageGenOptions& options, const char* stage, double fraction) {
  internal::report_progress(options.progress, stage, fraction, "build_cage");
}

/// The q-quantile (0..1) of the distance from each point to its nearest
/// other point: the sampling spacing of a point cloud. Uniform hash grid
/// with rings grown until the nearest point is certain.
double nearest_spacing_quantile(MatrixCRef P, double q) {
  const Index n = P.rows();
  if (n < 2) return 0.0;
  const Eigen::RowVector3d lo = P.colwise().minCoeff();
  const double diag = bounding_box_diagonal(P);
  const double h = std::max(diag / std::cbrt(static_cast<double>(n)), 1e-300);
  const auto cell_of = [&](const Eigen::RowVector3d& x) {
    const Eigen::Array3d c = ((x - lo).array() / h).floor();
    return Eigen::Array3i(static_cast<int>(c(0)), static_cast<int>(c(1)), static_cast<int>(c(2)));
  };
  const auto key = [](int i, int j, int k) {
    return (static_cast<std::int64_t>(i + (1 << 20)) << 42) |
           (static_cast<std::int64_t>(j + (1 << 20)) << 21) | static_cast<std::int64_t>(k + (1 << 20));
  };
  std::unordered_map<std::int64_t, std::vector<Index>> cells;
  for (Index i = 0; i < n; ++i) {
    const Eigen::Array3i c = cell_of(P.row(i));
    cells[key(c(0), c(1), c(2))].push_back(i);
  }
  Eigen::VectorXd nearest(n);
  internal::parallel_for(n, [&](std::ptrdiff_t i) {
    const Eigen::RowVector3d x = P.row(i);
    const Eigen::Array3i c = cell_of(x);
    double best = std::numeric_limits<double>::infinity();
    for (int r = 1;; ++r) {
      for (int di = -r; di <= r; ++di)
        for (int dj = -r; dj <= r; ++dj)
          for (int dk = -r; dk <= r; ++dk) {
            // Only the shell of the cube of radius r is new.
            if (r > 1 && std::max({std::abs(di), std::abs(dj), std::abs(dk)}) != r) continue;
            const auto it = cells.find(key(c(0) + di, c(1) + dj, c(2) + dk));
            if (it == cells.end()) continue;
            for (const Index j : it->second)
              if (j != i) best = std::min(best, (P.row(j) - x).squaredNorm());
          }
      // Everything within r cells of x has been seen.
      if (std::sqrt(best) <= r * h || r > 64) break;
    }
    nearest(i) = std::sqrt(best);
  });
  std::sort(nearest.data(), nearest.data() + n);
  const auto k = static_cast<Index>(std::floor(q * static_cast<double>(n - 1)));
  return nearest(std::clamp<Index>(k, 0, n - 1));
}

CageMeasures measure(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef V, IndexMatrixCRef F,
                     const CageMeasureOptions& options, const CageValidity& validity,
                     bool with_far);

/// Whether the points span a volume (not all on a plane, a line or a point).
bool spans_volume(MatrixCRef P) {
  if (P.rows() < 4) return false;
  const Eigen::RowVector3d centre = P.colwise().mean();
  const Eigen::Matrix3d M = (P.rowwise() - centre).transpose() * (P.rowwise() - centre);
  const Eigen::Vector3d s = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(M).eigenvalues();
  return s(0) > 1e-12 * s(2);
}

CageGenResult build(const WrapInput& in, MatrixCRef enclose, const CageGenOptions& options,
                    Mesh* wrap_out = nullptr) {
  const auto start = Clock::now();
  CageGenResult result;
  result.diagonal = bounding_box_diagonal(enclose);
  if (!spans_volume(enclose))
    throw InvalidInputError("build_cage: the points span no volume (all on a plane, a line or a point)");
  result.alpha = result.diagonal / options.resolution;
  // A point cloud has no faces to stop the wrap: alpha must exceed the gaps
  // between samples, or the wrap slips between them and wraps each point.
  if (in.cloud) result.alpha = std::max(result.alpha, 2.0 * nearest_spacing_quantile(enclose, 0.99));
  result.enclosed_points = enclose.rows();

  std::string last_problem;
  for (int attempt = 0; attempt < options.max_attempts; ++attempt) {
    const double relative = options.offset * std::pow(options.offset_growth, attempt);
    const double offset = relative * result.diagonal;
    result.attempts = attempt + 1;

    auto t = Clock::now();
    report(options, "cage: wrap", 0.0);
    const Mesh wrap = options.separate_parts && in.parts > 1
                          ? wrap_parts(in, result.alpha, offset)
                          : internal::alpha_wrap(in.V, in.F, in.loose, result.alpha, offset);
    report(options, "cage: wrap", 1.0);
    result.timings.wrap += ms_since(t);

    t = Clock::now();
    internal::HullSimplifyOptions simplify;
    simplify.target_vertices = options.target_vertices;
    simplify.uniformity = options.uniformity;
    simplify.relax_passes = options.relax_passes;
    simplify.margin = 0.5 * offset;
    simplify.progress = [&](double f) {
      return !options.progress || options.progress("cage: simplify", f);
    };
    report(options, "cage: simplify", 0.0);
    Mesh cage = internal::simplify_enclosing(wrap, enclose, simplify);
    report(options, "cage: simplify", 1.0);
    result.timings.simplify += ms_since(t);

    t = Clock::now();
    report(options, "cage: check", 0.0);
    const CageValidity validity = check_generated_cage(cage.V, cage.F, enclose);
    if (!validity.ok()) {
      result.timings.check += ms_since(t);
      last_problem = validity.problem;
      continue;
    }
    // The far volume is for comparing cages (measure_cage); it costs a
    // winding number of the shape per grid cell, which the build skips.
    result.measures =
        measure(cage.V, cage.F, in.shape_V, in.shape_F, {},
                enclose.rows() == in.shape_V.rows() ? validity
                                                    : check_generated_cage(cage.V, cage.F, in.shape_V),
                false);
    report(options, "cage: check", 1.0);
    result.timings.check += ms_since(t);

    result.C = std::move(cage.V);
    result.CF = std::move(cage.F);
    result.component_genus = validity.component_genus;
    result.enclosed_min_winding_number = validity.min_winding_number;
    result.offset = relative;
    result.offset_absolute = offset;
    result.wrap_vertices = wrap.V.rows();
    result.timings.total = ms_since(start);
    if (wrap_out != nullptr) *wrap_out = wrap;
    return result;
  }
  throw SolverError("build_cage: no cage passed the checks after " +
                    std::to_string(options.max_attempts) + " offsets up to " +
                    std::to_string(options.offset *
                                   std::pow(options.offset_growth, options.max_attempts - 1)) +
                    " of the diagonal; last problem: " + last_problem);
}

/// Rotation and translation (R, t) minimising ||X R^T + t - Y||.
void rigid_fit(MatrixCRef X, MatrixCRef Y, Eigen::Matrix3d& R, Eigen::RowVector3d& t) {
  const Eigen::RowVector3d cx = X.colwise().mean(), cy = Y.colwise().mean();
  const Eigen::Matrix3d H = (X.rowwise() - cx).transpose() * (Y.rowwise() - cy);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
  R = svd.matrixV() * D * svd.matrixU().transpose();
  t = cy - cx * R.transpose();
}

WrapInput single_shape(MatrixCRef V, IndexMatrixCRef F) {
  WrapInput in;
  in.V = V;
  in.F = F.rows() > 0 ? Eigen::MatrixXi(F) : Eigen::MatrixXi(0, 3);
  in.loose = loose_points(V, in.F);
  in.part = vertex_parts(V.rows(), in.F, in.parts);
  in.cloud = F.rows() == 0;
  in.shape_V = V;
  in.shape_F = in.F;
  return in;
}

}  // namespace

CageGenResult build_cage(MatrixCRef V, IndexMatrixCRef F, const CageGenOptions& options) {
  require_input(V, F, options, "build_cage");
  return build(single_shape(V, F), V, options);
}

namespace internal {

CageGenResult build_cage_keeping_wrap(MatrixCRef V, IndexMatrixCRef F, const CageGenOptions& options,
                                      Mesh& wrap) {
  require_input(V, F, options, "build_cage");
  return build(single_shape(V, F), V, options, &wrap);
}

std::optional<CageGenResult> rebuild_cage(const Mesh& wrap, MatrixCRef V, IndexMatrixCRef F,
                                          const CageGenResult& first, const CageGenOptions& options,
                                          const std::vector<double>& importance, std::string& problem) {
  const auto start = Clock::now();
  CageGenResult r = first;
  r.timings = {};
  HullSimplifyOptions simplify;
  simplify.target_vertices = options.target_vertices;
  simplify.uniformity = options.uniformity;
  simplify.relax_passes = options.relax_passes;
  simplify.margin = 0.5 * first.offset_absolute;
  simplify.importance = importance;
  Mesh cage = simplify_enclosing(wrap, V, simplify);
  r.timings.simplify = ms_since(start);
  const auto t = Clock::now();
  const CageValidity validity = check_generated_cage(cage.V, cage.F, V);
  r.timings.check = ms_since(t);
  if (!validity.ok()) {
    problem = validity.problem;
    return std::nullopt;
  }
  const Eigen::MatrixXi F0 = F.rows() > 0 ? Eigen::MatrixXi(F) : Eigen::MatrixXi(0, 3);
  r.measures = measure(cage.V, cage.F, V, F0, {}, validity, false);
  r.C = std::move(cage.V);
  r.CF = std::move(cage.F);
  r.component_genus = validity.component_genus;
  r.enclosed_min_winding_number = validity.min_winding_number;
  r.attempts = 1;
  r.timings.total = ms_since(start);
  return r;
}

}  // namespace internal

CageGenResult build_cage_for_sequence(const Sequence& sequence, IndexMatrixCRef F,
                                      Index reference_frame, const CageGenOptions& options) {
  if (sequence.frames() == 0) throw InvalidInputError("build_cage_for_sequence: no frames");
  if (reference_frame < 0 || reference_frame >= sequence.frames())
    throw InvalidInputError("build_cage_for_sequence: reference frame " +
                            std::to_string(reference_frame) + " out of range [0, " +
                            std::to_string(sequence.frames()) + ")");
  const Eigen::MatrixXd P_R = sequence.frame(reference_frame);
  require_input(P_R, F, options, "build_cage_for_sequence");
  require_finite(sequence.X, "build_cage_for_sequence: frames");
  const Index n = sequence.points(), T = sequence.frames();
  const Eigen::MatrixXi F0 = F.rows() > 0 ? Eigen::MatrixXi(F) : Eigen::MatrixXi(0, 3);

  WrapInput in;
  in.V.resize(n * T, 3);
  in.F.resize(F0.rows() * T, 3);
  for (Index t = 0; t < T; ++t) {
    Eigen::Matrix3d R;
    Eigen::RowVector3d shift;
    rigid_fit(sequence.frame(t), P_R, R, shift);
    in.V.middleRows(t * n, n) = (sequence.frame(t) * R.transpose()).rowwise() + shift;
    in.F.middleRows(t * F0.rows(), F0.rows()) = F0.array() + static_cast<int>(t * n);
  }
  in.loose = loose_points(in.V, in.F);
  Index parts = 0;
  const std::vector<Index> part0 = vertex_parts(n, F0, parts);
  in.parts = parts;
  in.part.resize(static_cast<std::size_t>(n * T));
  for (Index t = 0; t < T; ++t)
    std::copy(part0.begin(), part0.end(), in.part.begin() + static_cast<std::ptrdiff_t>(t * n));
  in.cloud = F0.rows() == 0;
  in.shape_V = P_R;
  in.shape_F = F0;
  return build(in, in.V, options);
}

namespace {

/// Manifold vertices: the faces around each vertex form a single fan. A
/// vertex of no face is not manifold either; `unused` then names the first.
bool vertex_fans_are_single(MatrixCRef C, IndexMatrixCRef CF, std::string& unused) {
  bool manifold_vertices = true;
  std::vector<std::vector<std::pair<int, int>>> fan(static_cast<std::size_t>(C.rows()));
  for (Index f = 0; f < CF.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      fan[static_cast<std::size_t>(CF(f, k))].emplace_back(CF(f, (k + 1) % 3), CF(f, (k + 2) % 3));
  for (Index v = 0; v < C.rows() && manifold_vertices; ++v) {
    auto& wedges = fan[static_cast<std::size_t>(v)];
    if (wedges.empty()) continue;  // unused vertex: reported below
    std::map<int, int> next;
    for (const auto& [a, b] : wedges) next[a] = b;
    if (next.size() != wedges.size()) {
      manifold_vertices = false;
      break;
    }
    std::size_t steps = 0;
    int x = wedges.front().first;
    do {
      const auto it = next.find(x);
      if (it == next.end()) break;
      x = it->second;
      ++steps;
    } while (x != wedges.front().first && steps <= wedges.size());
    if (steps != wedges.size() || x != wedges.front().first) manifold_vertices = false;
  }
  for (Index v = 0; v < C.rows(); ++v)
    if (fan[static_cast<std::size_t>(v)].empty()) {
      manifold_vertices = false;
      unused = "cage vertex " + std::to_string(v) + " belongs to no face";
      break;
    }
  return manifold_vertices;
}

/// Shells, their genus (Euler characteristic) and orientation: sets
/// `components`, `component_genus` and `genus` of `r`; true when every
/// shell encloses a positive volume (faces oriented outward).
bool measure_shells(MatrixCRef C, IndexMatrixCRef CF, CageValidity& r) {
  Index count = 0;
  const std::vector<Index> part = vertex_parts(C.rows(), CF, count);
  std::vector<Index> fv(static_cast<std::size_t>(count), 0), ff(static_cast<std::size_t>(count), 0),
      fe(static_cast<std::size_t>(count), 0);
  std::vector<double> vol(static_cast<std::size_t>(count), 0.0);
  for (Index v = 0; v < C.rows(); ++v) ++fv[static_cast<std::size_t>(part[static_cast<std::size_t>(v)])];
  for (Index f = 0; f < CF.rows(); ++f) {
    const auto s = static_cast<std::size_t>(part[static_cast<std::size_t>(CF(f, 0))]);
    ++ff[s];
    const Eigen::Vector3d a = C.row(CF(f, 0)), b = C.row(CF(f, 1)), c = C.row(CF(f, 2));
    vol[s] += a.dot(b.cross(c)) / 6.0;
  }
  // Undirected edges per shell, for its Euler characteristic.
  std::map<std::pair<int, int>, int> directed;
  for (Index f = 0; f < CF.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++directed[{CF(f, k), CF(f, (k + 1) % 3)}];
  for (const auto& [e, c] : directed)
    if (e.first < e.second || directed.find({e.second, e.first}) == directed.end())
      ++fe[static_cast<std::size_t>(part[static_cast<std::size_t>(e.first)])];
  r.components = count;
  bool outward = true;
  for (std::size_t s = 0; s < static_cast<std::size_t>(count); ++s) {
    const Index chi = fv[s] - fe[s] + ff[s];
    const Index genus = (2 - chi) / 2;
    r.component_genus.push_back(genus);
    r.genus += genus;
    if (!(vol[s] > 0)) outward = false;
  }
  return outward;
}

}  // namespace

CageValidity check_generated_cage(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) {
  CageValidity r;
  const auto fail = [&](const std::string& why) {
    if (r.problem.empty()) r.problem = why;
  };
  // Sizes, finite vertices, indices in range, closed and consistently
  // oriented: the cage check every cage passes. It counts no component
  // when it stopped at the first three.
  const CageCheckResult base = check_cage(C, CF);
  if (base.components == 0) {
    fail(base.problem);
    return r;
  }
  const bool closed = base.closed, oriented = base.consistently_oriented;
  r.closed = closed;
  if (!closed) fail("the cage is not closed: some edge does not have exactly two faces");
  if (closed && !oriented) fail("the cage faces are not consistently oriented");

  std::string unused;
  const bool manifold_vertices = vertex_fans_are_single(C, CF, unused);
  if (!unused.empty()) fail(unused);
  r.manifold = closed && manifold_vertices;
  if (closed && !manifold_vertices) fail("the cage has a non-manifold vertex");

  const bool outward = measure_shells(C, CF, r);
  r.oriented = closed && oriented && outward;
  if (closed && oriented && !outward) fail("a shell of the cage is oriented inward");

  if (r.manifold && oriented) {
    r.self_intersection_free = !internal::cgal_self_intersects(C, CF);
    if (!r.self_intersection_free) fail("the cage intersects itself");
  }

  if (P.rows() > 0) {
    const Eigen::VectorXd w = winding_numbers(C, CF, P);
    r.min_winding_number = w.minCoeff();
    r.points_outside = (w.array() <= 0.5).count();
    if (r.points_outside > 0)
      fail(std::to_string(r.points_outside) + " of " + std::to_string(P.rows()) +
           " points are outside the cage (winding number <= 0.5)");
  } else {
    r.min_winding_number = 1.0;
  }
  return r;
}

namespace {

CageMeasures measure(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef V, IndexMatrixCRef F,
                     const CageMeasureOptions& options, const CageValidity& validity,
                     bool with_far) {
  CageMeasures m;
  m.vertices = C.rows();
  m.faces = CF.rows();
  m.components = validity.components;
  m.genus = validity.genus;
  m.points_outside = validity.points_outside;
  m.min_winding_number = validity.min_winding_number;
  m.volume = signed_volume(C, CF);
  const double diag = bounding_box_diagonal(V);
  m.hull_volume = internal::convex_hull_volume(V);

  Index parts = 0;
  if (F.rows() > 0) vertex_parts(V.rows(), F, parts);
  // Parts may overlap or nest: their union is counted on a grid, where the
  // shape's winding number is also what tells the far volume from the inside.
  const bool need_grid = with_far || parts > 1;
  double cell = 0;
  Eigen::MatrixXd inside;
  Eigen::VectorXd w_shape;
  if (need_grid) {
    inside = grid_inside(C, CF, options.samples, cell);
    if (F.rows() > 0) w_shape = winding_numbers(V, F, inside);
  }
  if (parts == 1) {
    // Exact when closed; captures' small holes change it little.
    m.shape_volume = std::abs(signed_volume(V, F));
  } else if (parts > 1) {
    m.shape_volume = static_cast<double>((w_shape.array() > 0.5).count()) * cell;
  }
  m.ratio_to_hull = F.rows() == 0;
  const double denominator = m.ratio_to_hull ? m.hull_volume : m.shape_volume;
  m.volume_ratio = denominator > 0 ? m.volume / denominator : 0.0;

  if (with_far && inside.rows() > 0) {
    const std::vector<char> near = near_points(V, inside, options.far_distance * diag);
    Index far = 0;
    for (Index i = 0; i < inside.rows(); ++i)
      if (!near[static_cast<std::size_t>(i)] && (w_shape.size() == 0 || w_shape(i) <= 0.5)) ++far;
    m.far_volume_fraction = static_cast<double>(far) / static_cast<double>(inside.rows());
  }

  double farthest = 0;
  for (Index i = 0; i < C.rows(); ++i)
    farthest = std::max(farthest, (V.rowwise() - C.row(i)).rowwise().squaredNorm().minCoeff());
  m.max_vertex_distance = std::sqrt(farthest) / diag;
  return m;
}

}  // namespace

CageMeasures measure_cage(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef V, IndexMatrixCRef F,
                          const CageMeasureOptions& options) {
  if (V.rows() == 0 || V.cols() != 3) throw InvalidInputError("measure_cage: the shape has no points");
  if (C.rows() < kMinCageVertices || C.cols() != 3 || CF.rows() < kMinCageFaces || CF.cols() != 3)
    throw InvalidInputError("measure_cage: a cage needs at least 4 vertices and 4 triangles");
  return measure(C, CF, V, F, options, check_generated_cage(C, CF, V), true);
}

}  // namespace cager
