#pragma once
// The CGAL steps of the cage builder behind plain Eigen signatures, so that
// CGAL's heavy headers are compiled in as few translation units as possible
// (wrap.cpp, simplify.cpp, checks.cpp) and the driver stays plain C++.

#include <cager/mesh.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace cager::internal {

/// Alpha wrap (CGAL Alpha_wrap_3) of the non-degenerate triangles of (V, F)
/// together with the points `loose` (#L by 3: vertices no face covers, or a
/// whole point cloud). Closed, 2-manifold, outward, intersection-free.
Mesh alpha_wrap(MatrixCRef V, IndexMatrixCRef F, MatrixCRef loose, double alpha, double offset);

/// Statistics of one constrained simplification.
struct HullSimplifyStats {
  Index collapses = 0;
  Index refused_no_placement = 0;  ///< placements with no point outside every neighbouring plane
  Index refused_intersection = 0;  ///< new faces would cross the surface or fold
  Index relax_moves = 0;           ///< accepted vertex moves of the relaxation
};

struct HullSimplifyOptions {
  Index target_vertices = 4;
  /// Weight of area x squared edge length added to the quadric cost: short
  /// edges go first, for rounder triangles and an even vertex spread.
  double uniformity = 0;
  /// Passes of constrained uniform-Laplacian relaxation after the collapses.
  int relax_passes = 0;
  /// Least distance (absolute) the relaxation keeps between points and surface.
  double margin = 0;
  /// Importance of each input vertex (empty: all 1, else #V values >= 1): a
  /// collapse costs its quadric cost times the larger importance of its two
  /// vertices, and the kept vertex takes that larger value, so that regions
  /// of high importance keep more vertices.
  std::vector<double> importance;
  std::function<bool(double)> progress;
};

/// Quadric edge collapse of a closed, 2-manifold, intersection-free mesh down
/// to `target_vertices`, where every new vertex lies outside the planes of the
/// faces it replaces (progressive hulls) and no collapse creates an
/// intersection; then a relaxation that moves each vertex toward the centroid
/// of its neighbours where that sweeps over none of `points` (#P by 3), keeps
/// them `margin` away and creates no intersection. `progress` returns false to
/// cancel.
Mesh simplify_enclosing(const Mesh& mesh, MatrixCRef points, const HullSimplifyOptions& options,
                        HullSimplifyStats* stats = nullptr);

/// CGAL's Polygon_mesh_processing::does_self_intersect on a triangle mesh.
bool cgal_self_intersects(MatrixCRef V, IndexMatrixCRef F);

/// True when the closed surfaces a and b intersect or one lies inside the other.
bool closed_meshes_overlap(const Mesh& a, const Mesh& b);

/// Volume of the convex hull of P (#P by 3); 0 when P spans no volume.
double convex_hull_volume(MatrixCRef P);

}  // namespace cager::internal
