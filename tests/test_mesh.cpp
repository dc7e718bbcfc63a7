#include <cager/coordinates/coordinates.hpp>
#include <cager/demo.hpp>
#include <cager/errors.hpp>
#include <cager/mesh.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

namespace {

TEST(Mesh, CubeIsAValidCage) {
  const cager::Mesh c = cager::test::cube();
  const auto r = cager::check_cage(c.V, c.F);
  EXPECT_TRUE(r.ok()) << r.problem;
  EXPECT_NEAR(r.volume, 8.0, 1e-12);
  EXPECT_EQ(cager::edges(c.F).rows(), 18);
  EXPECT_DOUBLE_EQ(cager::bounding_box_diagonal(c.V), std::sqrt(12.0));
}

TEST(Mesh, EdgesOfARepeatedVertexTriangleAreItsTwoDistinctVertices) {
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2,  //
      3, 3, 1;   // f i i j: one edge (1, 3), no (3, 3)
  const Eigen::MatrixXi E = cager::edges(F);
  ASSERT_EQ(E.rows(), 4);
  for (Eigen::Index e = 0; e < E.rows(); ++e) EXPECT_LT(E(e, 0), E(e, 1)) << "edge " << e;
  EXPECT_EQ(E(3, 0), 1);
  EXPECT_EQ(E(3, 1), 3);
}

TEST(Mesh, TestShapesAreValidCages) {
  for (const cager::Mesh& m : {cager::test::tetrahedron(), cager::test::icosphere(2),
                               cager::test::box(1, 2, 3, 2, 3, 4)}) {
    const auto r = cager::check_cage(m.V, m.F);
    EXPECT_TRUE(r.ok()) << r.problem;
    // Euler characteristic of a sphere.
    EXPECT_EQ(m.V.rows() - cager::edges(m.F).rows() + m.F.rows(), 2);
  }
}

TEST(Mesh, DetectsInwardOpenAndInconsistentCages) {
  cager::Mesh c = cager::test::cube();
  cager::Mesh inward = c;
  inward.F.col(1).swap(inward.F.col(2));
  auto r = cager::check_cage(inward.V, inward.F);
  EXPECT_FALSE(r.outward);
  EXPECT_TRUE(r.closed);
  EXPECT_NE(r.problem.find("inward"), std::string::npos);

  cager::Mesh open = c;
  open.F.conservativeResize(11, 3);
  r = cager::check_cage(open.V, open.F);
  EXPECT_FALSE(r.closed);
  EXPECT_EQ(r.boundary_edges, 3);

  cager::Mesh flipped = c;
  std::swap(flipped.F(0, 1), flipped.F(0, 2));
  r = cager::check_cage(flipped.V, flipped.F);
  EXPECT_FALSE(r.consistently_oriented);
  EXPECT_THROW(cager::require_valid_cage(flipped.V, flipped.F, "cage.obj"), cager::InvalidInputError);

  cager::Mesh bad_index = c;
  bad_index.F(4, 0) = 99;
  EXPECT_FALSE(cager::check_cage(bad_index.V, bad_index.F).ok());
  cager::Mesh nan = c;
  nan.V(2, 1) = std::nan("");
  EXPECT_FALSE(cager::check_cage(nan.V, nan.F).ok());
}

TEST(Mesh, MakeSequenceChecksFrameShapes) {
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(5, 3), b = Eigen::MatrixXd::Random(5, 3);
  const cager::Sequence s = cager::make_sequence({a, b});
  EXPECT_EQ(s.frames(), 2);
  EXPECT_EQ(s.points(), 5);
  EXPECT_EQ(Eigen::MatrixXd(s.frame(1)), b);
  EXPECT_THROW(cager::make_sequence({a, Eigen::MatrixXd::Random(4, 3)}), cager::InvalidInputError);
}

TEST(Mesh, ConcatenateKeepsVertexOrderAndShiftsFaces) {
  const cager::Mesh a = cager::test::tetrahedron(), b = cager::test::cube();
  const cager::Mesh both = cager::concatenate({a, b, a});
  const Eigen::Index na = a.V.rows(), nb = b.V.rows();
  ASSERT_EQ(both.V.rows(), 2 * na + nb);
  ASSERT_EQ(both.F.rows(), 2 * a.F.rows() + b.F.rows());
  EXPECT_EQ(both.V.topRows(na), a.V);
  EXPECT_EQ(both.V.middleRows(na, nb), b.V);
  EXPECT_EQ(both.F.middleRows(a.F.rows(), b.F.rows()), (b.F.array() + static_cast<int>(na)).matrix());
  EXPECT_EQ(both.F.bottomRows(a.F.rows()), (a.F.array() + static_cast<int>(na + nb)).matrix());
  // Each part stays a closed, consistently oriented surface, so the union is a valid cage.
  EXPECT_TRUE(cager::check_cage(both.V, both.F).ok());
  EXPECT_EQ(cager::concatenate({}).V.rows(), 0);
}

TEST(Demo, SceneIsConsistent) {
  const cager::DemoScene d = cager::make_demo_scene({.frames = 10, .resolution = 16});
  EXPECT_TRUE(cager::check_cage(d.cage.V, d.cage.F).ok());
  EXPECT_EQ(d.sequence.points(), d.shape.V.rows());
  EXPECT_EQ(d.sequence.frames(), 10);
  EXPECT_LT((Eigen::MatrixXd(d.sequence.frame(0)) - d.shape.V).cwiseAbs().maxCoeff(), 1e-12);
  // The shape sits strictly inside its cage.
  EXPECT_TRUE(((d.shape.V.cwiseAbs().rowwise() - d.cage.V.cwiseAbs().colwise().maxCoeff()).array() < 0).all());
  // And the animation really moves it.
  EXPECT_GT((Eigen::MatrixXd(d.sequence.frame(5)) - d.shape.V).cwiseAbs().maxCoeff(), 0.1);
}

}  // namespace

namespace {

TEST(CageCheck, FlatCageIsNamedFlatNotInward) {
  // A closed, consistently oriented "pillow": a quad in the plane z = 0, its
  // top split along one diagonal, its bottom along the other.
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  Eigen::MatrixXi F(4, 3);
  F << 0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 2;
  const auto r = cager::check_cage(V, F);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.consistently_oriented);
  EXPECT_TRUE(r.flat);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.problem.find("flat"), std::string::npos) << r.problem;
  EXPECT_EQ(r.problem.find("inward"), std::string::npos) << r.problem;
  EXPECT_FALSE(cager::check_cage(cager::test::cube().V, cager::test::cube().F).flat);
}

TEST(CageCheck, UnreferencedVertexIsNamed) {
  cager::Mesh c = cager::test::cube();
  Eigen::MatrixXd V(9, 3);
  V << c.V, c.V.row(3);  // a duplicate of vertex 3 that no face uses
  const auto r = cager::check_cage(V, c.F);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.unreferenced_vertices, 1);
  EXPECT_EQ(r.first_unreferenced_vertex, 8);
  EXPECT_NE(r.problem.find("vertex 8 is used by no face"), std::string::npos) << r.problem;
  try {
    cager::require_valid_cage(V, c.F, "cage.obj");
    FAIL() << "accepted";
  } catch (const cager::InvalidInputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("cage.obj: vertex 8", 0), 0u) << e.what();
  }
}

TEST(CageCheck, ComponentsAreCountedAndAnEmptyOneIsNamed) {
  const cager::Mesh a = cager::test::cube();
  cager::Mesh b = cager::test::cube();
  b.V.col(0).array() += 10.0;  // a second cube, far away
  const cager::Mesh both = cager::concatenate({a, b});
  const auto r = cager::check_cage(both.V, both.F);
  EXPECT_TRUE(r.ok()) << r.problem;  // several closed components are a valid cage
  EXPECT_EQ(r.components, 2);
  EXPECT_EQ(cager::check_cage(a.V, a.F).components, 1);
  const Eigen::VectorXi label = cager::connected_components(both.V.rows(), both.F);
  EXPECT_EQ(label.head(8), Eigen::VectorXi::Zero(8));
  EXPECT_EQ(label.tail(8), Eigen::VectorXi::Ones(8));
  const Eigen::MatrixXd inside_a = cager::test::random_points(50, -0.9, 0.9, 3);
  EXPECT_EQ(cager::component_enclosing_nothing(both.V, both.F, inside_a), 1);
  EXPECT_EQ(cager::component_enclosing_nothing(a.V, a.F, inside_a), -1);
  Eigen::MatrixXd in_both(100, 3);
  in_both << inside_a, inside_a.rowwise() + Eigen::RowVector3d(10, 0, 0);
  EXPECT_EQ(cager::component_enclosing_nothing(both.V, both.F, in_both), -1);
  try {
    cager::require_components_enclose(both.V, both.F, inside_a, "two.obj");
    FAIL() << "accepted";
  } catch (const cager::InvalidInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("two.obj: the cage has 2 components and component 2 (8 vertices from vertex 8)"),
              std::string::npos) << m;
  }
}

TEST(CageCheck, OneMinimumCageForEveryCoordinateSystem) {
  // A tetrahedron is accepted by all three systems; fewer vertices or faces by none.
  const cager::Mesh t = cager::test::tetrahedron();
  const Eigen::MatrixXd P = cager::test::random_points_in_ball(5, 0.1, 4);
  for (auto system : {cager::CoordinateSystem::mvc, cager::CoordinateSystem::green, cager::CoordinateSystem::harmonic}) {
    cager::CoordinatesOptions o;
    o.system = system;
    o.harmonic.resolution = 16;
    EXPECT_NO_THROW(cager::compute_coordinates(t.V, t.F, P, o));
    EXPECT_THROW(cager::compute_coordinates(t.V.topRows(3), t.F.topRows(1), P, o), cager::InvalidInputError);
  }
  EXPECT_FALSE(cager::check_cage(t.V.topRows(3), t.F.topRows(1)).ok());
}

}  // namespace
