// Alpha wrapping of a triangle soup and loose points (CGAL Alpha_wrap_3, GPL).

#include "cagegen/cgal_steps.hpp"

#include <cager/errors.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>

#include <array>
#include <vector>

namespace cager::internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
namespace aw3 = CGAL::Alpha_wraps_3::internal;
// One oracle answering for the triangles and the points together: the public
// alpha_wrap_3 overloads take either, and a capture may need both (vertices
// left out of every face, or faces that are all degenerate).
using SoupOracle = aw3::Triangle_soup_oracle<Kernel>;
using Oracle = aw3::Point_set_oracle<Kernel, SoupOracle>;

}  // namespace

Mesh alpha_wrap(MatrixCRef V, IndexMatrixCRef F, MatrixCRef loose, double alpha, double offset) {
  if (!(alpha > 0) || !(offset > 0))
    throw InvalidInputError("alpha wrap: alpha and offset must be positive");
  std::vector<Point> points;
  points.reserve(static_cast<std::size_t>(V.rows()));
  for (Index i = 0; i < V.rows(); ++i) points.emplace_back(V(i, 0), V(i, 1), V(i, 2));
  std::vector<std::array<std::size_t, 3>> faces;
  faces.reserve(static_cast<std::size_t>(F.rows()));
  for (Index f = 0; f < F.rows(); ++f)
    faces.push_back({static_cast<std::size_t>(F(f, 0)), static_cast<std::size_t>(F(f, 1)),
                     static_cast<std::size_t>(F(f, 2))});
  std::vector<Point> loose_points;
  loose_points.reserve(static_cast<std::size_t>(loose.rows()));
  for (Index i = 0; i < loose.rows(); ++i)
    loose_points.emplace_back(loose(i, 0), loose(i, 1), loose(i, 2));

  Oracle oracle{Kernel()};
  if (!faces.empty()) oracle.base().add_triangle_soup(points, faces);
  if (!loose_points.empty()) oracle.add_point_set(loose_points);
  if (!oracle.do_call()) throw InvalidInputError("alpha wrap: nothing to wrap");

  SurfaceMesh wrap;
  aw3::Alpha_wrap_3<Oracle> builder(oracle);
  builder(alpha, offset, wrap);

  Mesh out;
  out.V.resize(static_cast<Index>(wrap.number_of_vertices()), 3);
  std::vector<Index> index(wrap.num_vertices(), -1);
  Index next = 0;
  for (const auto v : wrap.vertices()) {
    const Point& p = wrap.point(v);
    out.V.row(next) << p.x(), p.y(), p.z();
    index[v.idx()] = next++;
  }
  out.F.resize(static_cast<Index>(wrap.number_of_faces()), 3);
  Index row = 0;
  for (const auto f : wrap.faces()) {
    int c = 0;
    for (const auto v : CGAL::vertices_around_face(wrap.halfedge(f), wrap))
      out.F(row, c++) = static_cast<int>(index[v.idx()]);
    ++row;
  }
  return out;
}

}  // namespace cager::internal
