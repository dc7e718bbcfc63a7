// Exact geometric checks of the cage builder (CGAL Polygon_mesh_processing
// and convex hull), kept apart from the wrap and the simplification so each
// CGAL translation unit stays small.

#include "cagegen/cgal_steps.hpp"

#include <cager/cagegen/cagegen.hpp>
#include <cager/errors.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <Eigen/SVD>

#include <vector>

namespace cager {
namespace internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

/// Builds a halfedge mesh; false when a face cannot be added (the faces do
/// not form an oriented 2-manifold).
bool to_surface_mesh(MatrixCRef V, IndexMatrixCRef F, SurfaceMesh& sm) {
  std::vector<SurfaceMesh::Vertex_index> vi;
  vi.reserve(static_cast<std::size_t>(V.rows()));
  for (Index i = 0; i < V.rows(); ++i) vi.push_back(sm.add_vertex(Point(V(i, 0), V(i, 1), V(i, 2))));
  for (Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c)
      if (F(f, c) < 0 || F(f, c) >= V.rows()) return false;
    if (F(f, 0) == F(f, 1) || F(f, 1) == F(f, 2) || F(f, 0) == F(f, 2)) return false;
    if (sm.add_face(vi[F(f, 0)], vi[F(f, 1)], vi[F(f, 2)]) == SurfaceMesh::null_face()) return false;
  }
  return true;
}

}  // namespace

bool cgal_self_intersects(MatrixCRef V, IndexMatrixCRef F) {
  SurfaceMesh sm;
  if (!to_surface_mesh(V, F, sm))
    throw InvalidInputError("self_intersects: the faces do not form an oriented 2-manifold surface");
  return PMP::does_self_intersect(sm);
}

bool closed_meshes_overlap(const Mesh& a, const Mesh& b) {
  SurfaceMesh sa, sb;
  if (!to_surface_mesh(a.V, a.F, sa) || !to_surface_mesh(b.V, b.F, sb))
    throw InvalidInputError("closed_meshes_overlap: a surface is not an oriented 2-manifold");
  return PMP::do_intersect(sa, sb, CGAL::parameters::do_overlap_test_of_bounded_sides(true),
                           CGAL::parameters::do_overlap_test_of_bounded_sides(true));
}

double convex_hull_volume(MatrixCRef P) {
  if (P.rows() < 4) return 0.0;
  // CGAL's hull of coplanar points is a polygon; its volume is zero anyway, but
  // PMP::volume needs a closed mesh, so test the dimension first.
  const Eigen::RowVector3d centre = P.colwise().mean();
  const Eigen::MatrixXd centred = P.rowwise() - centre;
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::MatrixXd>(centred).singularValues();
  if (!(s(2) > 1e-12 * s(0))) return 0.0;
  std::vector<Point> points;
  points.reserve(static_cast<std::size_t>(P.rows()));
  for (Index i = 0; i < P.rows(); ++i) points.emplace_back(P(i, 0), P(i, 1), P(i, 2));
  SurfaceMesh hull;
  CGAL::convex_hull_3(points.begin(), points.end(), hull);
  if (!CGAL::is_closed(hull) || hull.number_of_faces() < 4) return 0.0;
  return PMP::volume(hull);
}

}  // namespace internal

bool self_intersects(MatrixCRef V, IndexMatrixCRef F) { return internal::cgal_self_intersects(V, F); }

}  // namespace cager
