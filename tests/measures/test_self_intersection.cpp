#include <cager/errors.hpp>
#include <cager/measures/self_intersection.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "support/shapes.hpp"

namespace cager {
namespace {

using V3 = Eigen::Vector3d;

bool meet(const V3& a0, const V3& a1, const V3& a2, const V3& b0, const V3& b1, const V3& b2) {
  return triangles_intersect(a0, a1, a2, b0, b1, b2, 1e-12);
}

TEST(TriangleIntersection, HandCases) {
  const V3 a0(0, 0, 0), a1(1, 0, 0), a2(0, 1, 0);
  // Crossing: a vertical triangle piercing a's interior.
  EXPECT_TRUE(meet(a0, a1, a2, V3(0.2, 0.2, -1), V3(0.3, 0.2, 1), V3(0.2, 0.3, 1)));
  // Separated by a gap above the plane, and by a gap in the plane.
  EXPECT_FALSE(meet(a0, a1, a2, V3(0.2, 0.2, 0.1), V3(0.3, 0.2, 1), V3(0.2, 0.3, 1)));
  EXPECT_FALSE(meet(a0, a1, a2, V3(0.6, 0.6, 0), V3(1, 1, 0), V3(0.6, 1, 0)));
  // Touching at a vertex: b's corner on a's corner, and on a's interior.
  EXPECT_TRUE(meet(a0, a1, a2, V3(1, 0, 0), V3(2, 0, 1), V3(2, 1, 1)));
  EXPECT_TRUE(meet(a0, a1, a2, V3(0.2, 0.2, 0), V3(0.5, 0.5, 1), V3(0.2, 0.7, 1)));
  // Sharing an edge (as separate triangles, shared parts count here).
  EXPECT_TRUE(meet(a0, a1, a2, a0, a1, V3(0, -1, 0.5)));
  // Coplanar: overlapping, one inside the other, crossing edges only.
  EXPECT_TRUE(meet(a0, a1, a2, V3(0.3, 0.3, 0), V3(1.3, 0.3, 0), V3(0.3, 1.3, 0)));
  EXPECT_TRUE(meet(a0, a1, a2, V3(0.1, 0.1, 0), V3(0.3, 0.1, 0), V3(0.1, 0.3, 0)));
  EXPECT_TRUE(meet(a0, a1, a2, V3(-0.1, 0.2, 0), V3(0.8, 0.2, 0), V3(0.3, -0.5, 0)));
  // Parallel planes a hair apart do not meet; a degenerate (segment) triangle piercing does.
  EXPECT_FALSE(meet(a0, a1, a2, a0 + V3(0, 0, 1e-6), a1 + V3(0, 0, 1e-6), a2 + V3(0, 0, 1e-6)));
  EXPECT_TRUE(meet(a0, a1, a2, V3(0.2, 0.2, -1), V3(0.2, 0.2, 1), V3(0.2, 0.2, 0.5)));
  EXPECT_FALSE(meet(a0, a1, a2, V3(2, 2, -1), V3(2, 2, 1), V3(2, 2, 0.5)));
  // Symmetric in its arguments.
  EXPECT_TRUE(meet(V3(0.2, 0.2, -1), V3(0.3, 0.2, 1), V3(0.2, 0.3, 1), a0, a1, a2));
}

// Two-face meshes: what adjacent faces share does not count.
Index pairs_of(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  return self_intersections(V, F).pairs.rows();
}

TEST(SelfIntersections, AdjacentFacesCountOnlyBeyondWhatTheyShare) {
  Eigen::MatrixXd V(5, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0.3, 0.3, 0.0;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 1, 3, 2;  // a flat square: shares an edge
  EXPECT_EQ(pairs_of(V, F), 0);
  F << 0, 1, 2, 1, 2, 4;  // folded flat onto the first face (vertex 4 is inside it)
  EXPECT_EQ(pairs_of(V, F), 1);
  V.row(4) << 0.3, 0.3, 0.3;  // a hinge at any angle: they share the edge only
  EXPECT_EQ(pairs_of(V, F), 0);
  // Sharing vertex 0 only: apart, touching only there, and crossing beyond it.
  V.row(3) << -1, 0, 0.5;
  V.row(4) << 0, -1, 0.5;
  F << 0, 1, 2, 0, 3, 4;
  EXPECT_EQ(pairs_of(V, F), 0);
  V.row(3) << 0.5, 0.2, 1;
  V.row(4) << 0.2, 0.5, -1;  // the edge 3-4 pierces face 0 away from vertex 0
  EXPECT_EQ(pairs_of(V, F), 1);
}

TEST(SelfIntersections, NoneOnValidOrRigidlyMovedCages) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.9, V3(1, -2, 0.5).normalized()).toRotationMatrix();
  for (const Mesh& cage : {test::cube(), test::icosphere(3), test::box(1, 0.5, 0.3, 4, 3, 2)}) {
    const SelfIntersectionResult r = self_intersections(cage.V, cage.F);
    EXPECT_EQ(r.pairs.rows(), 0);
    EXPECT_EQ(r.degenerate_faces, 0);
    const Eigen::MatrixXd moved = ((cage.V * R.transpose()).rowwise() + Eigen::RowVector3d(3, -7, 2)).eval();
    EXPECT_EQ(self_intersections(moved, cage.F).pairs.rows(), 0);
  }
}

TEST(SelfIntersections, AVertexPushedThroughTheFarSide) {
  const Mesh sphere = test::icosphere(2);
  Eigen::MatrixXd V = sphere.V;
  V.row(0) *= -1.5;  // its fan of faces now crosses the far side
  const SelfIntersectionResult r = self_intersections(V, sphere.F);
  ASSERT_GT(r.pairs.rows(), 0);
  // Every pair involves a face of the moved vertex, is ordered, and the list is sorted.
  for (Index k = 0; k < r.pairs.rows(); ++k) {
    EXPECT_LT(r.pairs(k, 0), r.pairs(k, 1));
    const bool fan = (sphere.F.row(r.pairs(k, 0)).array() == 0).any() ||
                     (sphere.F.row(r.pairs(k, 1)).array() == 0).any();
    EXPECT_TRUE(fan);
    if (k > 0) {
      EXPECT_TRUE(r.pairs(k - 1, 0) < r.pairs(k, 0) ||
                  (r.pairs(k - 1, 0) == r.pairs(k, 0) && r.pairs(k - 1, 1) < r.pairs(k, 1)));
    }
    const auto a = [&](int c) { return V3(V.row(sphere.F(r.pairs(k, 0), c))); };
    const auto b = [&](int c) { return V3(V.row(sphere.F(r.pairs(k, 1), c))); };
    EXPECT_TRUE(triangles_intersect(a(0), a(1), a(2), b(0), b(1), b(2), 1e-9));
  }
}

TEST(SelfIntersections, DegenerateFacesAreCountedApart) {
  Mesh cube = test::cube();
  cube.V.row(cube.F(0, 0)) = cube.V.row(cube.F(0, 1));  // face 0 collapses to an edge
  const SelfIntersectionResult r = self_intersections(cube.V, cube.F);
  EXPECT_GE(r.degenerate_faces, 1);
  for (Index k = 0; k < r.pairs.rows(); ++k) EXPECT_NE(r.pairs(k, 0), 0);
}

TEST(SelfIntersections, RejectsBadInput) {
  const Mesh cube = test::cube();
  Eigen::MatrixXi F = cube.F;
  F(0, 0) = -1;
  EXPECT_THROW(self_intersections(cube.V, F), InvalidInputError);
  EXPECT_THROW(self_intersections(cube.V, cube.F, {.tolerance = -1}), InvalidInputError);
}

}  // namespace
}  // namespace cager
