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
