// Automatic reference cages: every output must be a closed, 2-manifold,
// outward, self-intersection-free triangle mesh enclosing every input point.

#include <cager/cagegen/cagegen.hpp>
#include <cager/errors.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <string>
#include <random>
#include <vector>

namespace cager {
namespace {

constexpr double kPi = 3.14159265358979323846;

Mesh translated(Mesh m, const Eigen::RowVector3d& t) {
  m.V.rowwise() += t;
  return m;
}

/// Torus with major radius R and minor radius r around the z axis, outward.
Mesh torus(double R, double r, int nu, int nv) {
  Mesh m;
  m.V.resize(nu * nv, 3);
  m.F.resize(2 * nu * nv, 3);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      m.V.row(i * nv + j) << (R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
          r * std::sin(v);
    }
  int f = 0;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int a = i * nv + j, b = ((i + 1) % nu) * nv + j, c = ((i + 1) % nu) * nv + (j + 1) % nv,
                d = i * nv + (j + 1) % nv;
      m.F.row(f++) << a, b, c;
      m.F.row(f++) << a, c, d;
    }
  if (signed_volume(m.V, m.F) < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

/// Two thin legs (0.1 thick, 2 long) 0.15 apart, joined at the top: a "U"
/// upside down, the case of a quadruped's legs.
Mesh thin_legs() {
  const Mesh leg = test::box(0.05, 0.05, 1.0, 1, 1, 12);
  const Mesh top = test::box(0.2, 0.05, 0.05, 4, 1, 1);
  return concatenate({translated(leg, {-0.125, 0, 0}), translated(leg, {0.125, 0, 0}),
                 translated(top, {0, 0, 1.05})});
}

/// Asserts everything SPEC section 7 asks of a cage around P.
void expect_valid_cage(const CageGenResult& r, MatrixCRef P) {
  const CageValidity v = check_generated_cage(r.C, r.CF, P);
  EXPECT_TRUE(v.ok()) << v.problem;
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_TRUE(v.oriented);
  EXPECT_TRUE(v.self_intersection_free);
  EXPECT_EQ(v.points_outside, 0);
  EXPECT_GT(v.min_winding_number, 0.5);
  // The core library's own cage check agrees.
  const CageCheckResult core = check_cage(r.C, r.CF);
  EXPECT_TRUE(core.ok()) << core.problem;
  EXPECT_EQ(r.measures.components, v.components);
  EXPECT_EQ(r.measures.genus, v.genus);
  EXPECT_GT(r.enclosed_min_winding_number, 0.5);
  EXPECT_NEAR(r.measures.volume, signed_volume(r.C, r.CF), 1e-9 * std::abs(r.measures.volume));
}

// --- the checker itself must be able to fail --------------------------------

TEST(WindingNumbers, OneInsideZeroOutsideOfACube) {
  const Mesh c = test::cube();
  Eigen::MatrixXd P(4, 3);
  P << 0, 0, 0, 0.9, -0.9, 0.5, 3, 0, 0, 0, 0, -1.5;
  const Eigen::VectorXd w = winding_numbers(c.V, c.F, P);
  EXPECT_NEAR(w(0), 1.0, 1e-12);
  EXPECT_NEAR(w(1), 1.0, 1e-12);
  EXPECT_NEAR(w(2), 0.0, 1e-12);
  EXPECT_NEAR(w(3), 0.0, 1e-12);
}

TEST(WindingNumbers, HalfOnAnOpenHemisphereCap) {
  // A cube without its top face: seen from the centre of the missing face the
  // remaining five faces cover half the sphere of directions.
  Mesh c = test::cube();
  Eigen::MatrixXi F(c.F.rows() - 2, 3);
  Index k = 0;
  for (Index f = 0; f < c.F.rows(); ++f) {
    const bool top = c.V(c.F(f, 0), 2) > 0.5 && c.V(c.F(f, 1), 2) > 0.5 && c.V(c.F(f, 2), 2) > 0.5;
    if (!top) F.row(k++) = c.F.row(f);
  }
  ASSERT_EQ(k, F.rows());
  Eigen::MatrixXd P(1, 3);
  P << 0, 0, 1;
  EXPECT_NEAR(winding_numbers(c.V, F, P)(0), 0.5, 1e-12);
}

TEST(CheckGeneratedCage, AcceptsACubeAroundItsPoints) {
  const Mesh c = test::cube();
  const CageValidity v = check_generated_cage(c.V, c.F, test::random_points(50, -0.9, 0.9));
  EXPECT_TRUE(v.ok()) << v.problem;
  EXPECT_EQ(v.components, 1);
  EXPECT_EQ(v.genus, 0);
}

TEST(CheckGeneratedCage, RejectsPointsOutside) {
  const Mesh c = test::cube();
  const CageValidity v = check_generated_cage(c.V, c.F, test::random_points(50, -1.5, 1.5));
  EXPECT_FALSE(v.ok());
  EXPECT_GT(v.points_outside, 0);
}

TEST(CheckGeneratedCage, RejectsInwardOpenAndSelfIntersectingCages) {
  Mesh c = test::cube();
  Mesh flipped = c;
  flipped.F.col(1).swap(flipped.F.col(2));
  EXPECT_FALSE(check_generated_cage(flipped.V, flipped.F, Eigen::MatrixXd(0, 3)).oriented);

  const Mesh open{c.V, c.F.topRows(c.F.rows() - 1)};
  const CageValidity vo = check_generated_cage(open.V, open.F, Eigen::MatrixXd(0, 3));
  EXPECT_FALSE(vo.closed);
  EXPECT_FALSE(vo.ok());

  // Two overlapping cubes in one mesh: each closed, together intersecting.
  const Mesh two = concatenate({c, translated(c, {1, 0.5, 0.25})});
  const CageValidity vi = check_generated_cage(two.V, two.F, Eigen::MatrixXd(0, 3));
  EXPECT_TRUE(vi.closed);
  EXPECT_FALSE(vi.self_intersection_free);
  EXPECT_FALSE(vi.ok());
  EXPECT_TRUE(self_intersects(two.V, two.F));
  EXPECT_FALSE(self_intersects(c.V, c.F));
}

TEST(CheckGeneratedCage, RejectsANonManifoldVertex) {
  // Two cubes touching at one corner, as one mesh with the corner shared.
  Mesh a = test::cube();
  Mesh b = translated(test::cube(), {2, 2, 2});
  Mesh two = concatenate({a, b});
  Index ca = -1, cb = -1;
  for (Index i = 0; i < a.V.rows(); ++i)
    if ((a.V.row(i) - Eigen::RowVector3d(1, 1, 1)).norm() < 1e-12) ca = i;
  for (Index i = 0; i < b.V.rows(); ++i)
    if ((b.V.row(i) - Eigen::RowVector3d(1, 1, 1)).norm() < 1e-12) cb = a.V.rows() + i;
  ASSERT_GE(ca, 0);
  ASSERT_GE(cb, 0);
  for (Index f = 0; f < two.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (two.F(f, k) == cb) two.F(f, k) = static_cast<int>(ca);
  const CageValidity v = check_generated_cage(two.V, two.F, Eigen::MatrixXd(0, 3));
  EXPECT_TRUE(v.closed);
  EXPECT_FALSE(v.manifold);
  EXPECT_FALSE(v.ok());
}

TEST(CheckGeneratedCage, GenusOfATorus) {
  const Mesh t = torus(1.0, 0.3, 24, 12);
  const CageValidity v = check_generated_cage(t.V, t.F, Eigen::MatrixXd(0, 3));
  EXPECT_TRUE(v.ok()) << v.problem;
  EXPECT_EQ(v.genus, 1);
}

// --- built shapes -------------------------------------------------------------

TEST(BuildCage, SphereIsEnclosedTightlyNearTheTarget) {
  const Mesh s = test::icosphere(4);  // 2562 vertices
  CageGenOptions o;
  o.target_vertices = 200;
  const CageGenResult r = build_cage(s.V, s.F, o);
  expect_valid_cage(r, s.V);
  EXPECT_EQ(r.measures.components, 1);
  EXPECT_EQ(r.measures.genus, 0);
  EXPECT_LE(r.C.rows(), o.target_vertices);
  EXPECT_GE(r.C.rows(), o.target_vertices - 2);
  EXPECT_GT(r.measures.volume_ratio, 1.0);
  EXPECT_LT(r.measures.volume_ratio, 1.15);
  EXPECT_NEAR(r.measures.shape_volume, signed_volume(s.V, s.F), 1e-12);
  EXPECT_FALSE(r.measures.ratio_to_hull);
  EXPECT_GT(r.wrap_vertices, r.C.rows());
  EXPECT_GT(r.timings.total, 0.0);
}

TEST(BuildCage, ThinLimbsCloseTogetherStayApart) {
  const Mesh legs = thin_legs();
  CageGenOptions o;
  o.target_vertices = 150;
  const CageGenResult r = build_cage(legs.V, legs.F, o);
  expect_valid_cage(r, legs.V);
  EXPECT_EQ(r.measures.components, 1);
  EXPECT_EQ(r.measures.genus, 0);
  // Points in the gap between the legs, along their length, stay outside.
  Eigen::MatrixXd gap(5, 3);
  gap << 0, 0, -0.8, 0, 0, -0.4, 0, 0, 0, 0, 0, 0.4, 0, 0, 0.8;
  const Eigen::VectorXd w = winding_numbers(r.C, r.CF, gap);
  for (Index i = 0; i < w.rows(); ++i) EXPECT_LT(w(i), 0.5) << "gap point " << i;
}

TEST(BuildCage, TorusKeepsItsHole) {
  const Mesh t = torus(1.0, 0.3, 48, 16);
  CageGenOptions o;
  o.target_vertices = 120;
  const CageGenResult r = build_cage(t.V, t.F, o);
  expect_valid_cage(r, t.V);
  EXPECT_EQ(r.measures.genus, 1);
  Eigen::MatrixXd centre(1, 3);
  centre << 0, 0, 0;
  EXPECT_LT(winding_numbers(r.C, r.CF, centre)(0), 0.5);
  EXPECT_LT(r.measures.volume_ratio, 1.6);
}

/// An icosphere with a band of faces around the equator and every 17th face
/// removed: holes of about one face (0.15 across).
Mesh sphere_with_holes() {
  const Mesh s = test::icosphere(3);
  std::vector<Index> kept;
  for (Index f = 0; f < s.F.rows(); ++f) {
    const Eigen::RowVector3d c = (s.V.row(s.F(f, 0)) + s.V.row(s.F(f, 1)) + s.V.row(s.F(f, 2))) / 3;
    if (std::abs(c.z()) < 0.08 || f % 17 == 0) continue;
    kept.push_back(f);
  }
  Eigen::MatrixXi F(static_cast<Index>(kept.size()), 3);
  for (std::size_t k = 0; k < kept.size(); ++k) F.row(static_cast<Index>(k)) = s.F.row(kept[k]);
  return {s.V, F};
}

TEST(BuildCage, HolesNarrowerThanAlphaAreClosedOver) {
  const Mesh s = sphere_with_holes();
  ASSERT_FALSE(check_cage(s.V, s.F).closed);
  CageGenOptions o;
  o.target_vertices = 100;
  o.resolution = 12;  // alpha = 0.29, wider than every hole
  const CageGenResult r = build_cage(s.V, s.F, o);
  expect_valid_cage(r, s.V);
  EXPECT_EQ(r.measures.components, 1);
  EXPECT_EQ(r.measures.genus, 0);
  // The hollow inside is inside the cage: a solid, not a shell.
  Eigen::MatrixXd centre(1, 3);
  centre << 0, 0, 0;
  EXPECT_GT(winding_numbers(r.C, r.CF, centre)(0), 0.5);
}

TEST(BuildCage, HolesWiderThanAlphaStillGiveAValidEnclosingCage) {
  // The wrap enters the holes and wraps the sheet from both sides.
  const Mesh s = sphere_with_holes();
  CageGenOptions o;
  o.target_vertices = 300;
  o.resolution = 40;  // alpha = 0.087, narrower than the 0.15 holes
  const CageGenResult r = build_cage(s.V, s.F, o);
  expect_valid_cage(r, s.V);
}

TEST(BuildCage, NonManifoldAndDegenerateBitsAreEnclosed) {
  // A cube with a fin triangle hanging off one edge (a non-manifold edge), a
  // degenerate face, and a vertex no face references.
  Mesh c = test::box(1, 1, 1, 2, 2, 2);
  const Index n = c.V.rows();
  Eigen::MatrixXd V(n + 3, 3);
  V.topRows(n) = c.V;
  V.row(n) << 1.8, 1.0, 0.0;   // fin tip
  V.row(n + 1) << 0.0, 0.0, 1.6;  // loose point above the top
  V.row(n + 2) << 0.5, 0.5, 1.0;  // on the top face, in a degenerate face
  Index e0 = -1, e1 = -1;
  for (Index i = 0; i < n; ++i) {
    if ((c.V.row(i) - Eigen::RowVector3d(1, 1, 1)).norm() < 1e-12) e0 = i;
    if ((c.V.row(i) - Eigen::RowVector3d(1, 1, -1)).norm() < 1e-12) e1 = i;
  }
  ASSERT_GE(e0, 0);
  ASSERT_GE(e1, 0);
  Eigen::MatrixXi F(c.F.rows() + 2, 3);
  F.topRows(c.F.rows()) = c.F;
  F.row(c.F.rows()) << static_cast<int>(e0), static_cast<int>(e1), static_cast<int>(n);
  F.row(c.F.rows() + 1) << static_cast<int>(n + 2), static_cast<int>(n + 2), static_cast<int>(e0);
  CageGenOptions o;
  o.target_vertices = 60;
  const CageGenResult r = build_cage(V, F, o);
  expect_valid_cage(r, V);
}

TEST(BuildCage, SeveralPartsFarApartGiveSeveralShells) {
  const Mesh b = test::box(0.5, 0.5, 0.5, 3, 3, 3);
  const Mesh parts = concatenate({b, translated(b, {3, 0, 0}), translated(test::icosphere(2), {0, 3, 0})});
  CageGenOptions o;
  o.target_vertices = 90;
  const CageGenResult r = build_cage(parts.V, parts.F, o);
  expect_valid_cage(r, parts.V);
  EXPECT_EQ(r.measures.components, 3);
  EXPECT_EQ(r.component_genus, (std::vector<Index>{0, 0, 0}));
  EXPECT_LE(r.C.rows(), o.target_vertices);
}

TEST(BuildCage, SeparatePartsKeepsCloseNeighboursApart) {
  // Two boxes with a gap of 0.02: far more than twice the offset but below
  // alpha, so one wrap bridges them and separate parts does not.
  const Mesh b = test::box(0.5, 0.5, 0.5, 3, 3, 3);
  const Mesh two = concatenate({b, translated(b, {1.02, 0, 0})});
  CageGenOptions o;
  o.target_vertices = 60;
  o.resolution = 40;  // alpha = diagonal / 40, about 0.06
  o.offset = 0.002;
  const CageGenResult joint = build_cage(two.V, two.F, o);
  expect_valid_cage(joint, two.V);
  EXPECT_EQ(joint.measures.components, 1);
  o.separate_parts = true;
  const CageGenResult apart = build_cage(two.V, two.F, o);
  expect_valid_cage(apart, two.V);
  EXPECT_EQ(apart.measures.components, 2);
  Eigen::MatrixXd gap(1, 3);
  gap << 0.51, 0.2, 0.2;
  EXPECT_LT(winding_numbers(apart.C, apart.CF, gap)(0), 0.5);
  EXPECT_GT(winding_numbers(joint.C, joint.CF, gap)(0), 0.5);
}

TEST(BuildCage, SeparatePartsMergesNestedParts) {
  // A small box inside a big one: their wraps nest, so they become one shell.
  const Mesh outer = test::box(1, 1, 1, 3, 3, 3);
  const Mesh inner = test::box(0.3, 0.3, 0.3, 2, 2, 2);
  const Mesh both = concatenate({outer, inner});
  CageGenOptions o;
  o.target_vertices = 40;
  o.resolution = 40;
  o.separate_parts = true;
  const CageGenResult r = build_cage(both.V, both.F, o);
  expect_valid_cage(r, both.V);
  EXPECT_EQ(r.measures.components, 1);
}

TEST(BuildCage, PointCloudIsEnclosedAndComparedToItsHull) {
  const Eigen::MatrixXd P = test::random_points_in_ball(3000, 1.0, 3);
  CageGenOptions o;
  o.target_vertices = 150;
  const CageGenResult r = build_cage(P, Eigen::MatrixXi(0, 3), o);
  expect_valid_cage(r, P);
  EXPECT_TRUE(r.measures.ratio_to_hull);
  EXPECT_EQ(r.measures.shape_volume, 0.0);
  EXPECT_GT(r.measures.hull_volume, 0.9 * 4.0 / 3.0 * kPi * 0.95);
  EXPECT_GT(r.measures.volume_ratio, 1.0);
  EXPECT_LT(r.measures.volume_ratio, 1.3);
}

TEST(BuildCage, ResultIsDeterministic) {
  const Mesh legs = thin_legs();
  CageGenOptions o;
  o.target_vertices = 80;
  const CageGenResult a = build_cage(legs.V, legs.F, o);
  const CageGenResult b = build_cage(legs.V, legs.F, o);
  EXPECT_EQ(a.C, b.C);
  EXPECT_EQ(a.CF, b.CF);
}

TEST(BuildCage, ProgressCanCancel) {
  const Mesh s = test::icosphere(3);
  CageGenOptions o;
  o.progress = [](std::string_view stage, double) { return stage != "cage: simplify"; };
  EXPECT_THROW(build_cage(s.V, s.F, o), Cancelled);
}

TEST(BuildCage, BadInputIsAClearError) {
  const Mesh s = test::icosphere(1);
  CageGenOptions o;
  EXPECT_THROW(build_cage(Eigen::MatrixXd(0, 3), Eigen::MatrixXi(0, 3), o), InvalidInputError);
  Eigen::MatrixXd nan = s.V;
  nan(3, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(build_cage(nan, s.F, o), InvalidInputError);
  Eigen::MatrixXi bad = s.F;
  bad(0, 0) = static_cast<int>(s.V.rows());
  EXPECT_THROW(build_cage(s.V, bad, o), InvalidInputError);
  o.target_vertices = 3;
  try {
    build_cage(s.V, s.F, o);
    ADD_FAILURE() << "a target of 3 vertices was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("at least 4 vertices"), std::string::npos) << e.what();
  }
  o.target_vertices = 100;
  o.offset = 0;
  EXPECT_THROW(build_cage(s.V, s.F, o), InvalidInputError);
  o.offset = 0.01;
  o.resolution = -1;
  EXPECT_THROW(build_cage(s.V, s.F, o), InvalidInputError);
  // Points on a plane enclose no volume.
  Eigen::MatrixXd flat = test::random_points(100, -1, 1);
  flat.col(2).setZero();
  EXPECT_THROW(build_cage(flat, Eigen::MatrixXi(0, 3), CageGenOptions{}), InvalidInputError);
}

// --- measures for comparing cages -------------------------------------------------

TEST(MeasureCage, CubeAroundABall) {
  Mesh ball = test::icosphere(3);
  ball.V *= 0.5;
  const Mesh cube = test::cube();
  const CageMeasures m = measure_cage(cube.V, cube.F, ball.V, ball.F);
  EXPECT_EQ(m.vertices, 8);
  EXPECT_EQ(m.components, 1);
  EXPECT_EQ(m.genus, 0);
  EXPECT_EQ(m.points_outside, 0);
  EXPECT_NEAR(m.volume, 8.0, 1e-12);
  EXPECT_NEAR(m.shape_volume, signed_volume(ball.V, ball.F), 1e-12);
  EXPECT_NEAR(m.volume_ratio, 8.0 / m.shape_volume, 1e-9);
  EXPECT_NEAR(m.max_vertex_distance, (std::sqrt(3.0) - 0.5) / (std::sqrt(3.0)), 0.02);
  // Far: outside the ball by more than 5% of its diagonal (0.087): the cube
  // less a ball of radius about 0.587.
  const double expected = (8.0 - 4.0 / 3.0 * kPi * std::pow(0.5 + 0.05 * std::sqrt(3.0), 3)) / 8.0;
  EXPECT_NEAR(m.far_volume_fraction, expected, 0.03);
}

TEST(MeasureCage, TwoPartsCountTheirUnionOnce) {
  // Two overlapping boxes as separate parts: union volume, not the sum.
  const Mesh a = test::box(0.5, 0.5, 0.5, 4, 4, 4);
  const Mesh both = concatenate({a, translated(a, {0.5, 0, 0})});
  const Mesh cage = test::box(1.2, 0.7, 0.7, 1, 1, 1);
  const Mesh placed = translated(cage, {0.25, 0, 0});
  const CageMeasures m = measure_cage(placed.V, placed.F, both.V, both.F);
  EXPECT_NEAR(m.shape_volume, 1.5, 0.05);
}

TEST(MeasureCage, AMergingCageWastesMoreThanTheBuiltOne) {
  const Mesh legs = thin_legs();
  CageGenOptions o;
  o.target_vertices = 150;
  const CageGenResult r = build_cage(legs.V, legs.F, o);
  const CageMeasures built = measure_cage(r.C, r.CF, legs.V, legs.F);
  const Mesh block = test::box(0.25, 0.1, 1.15, 1, 1, 1);  // around both legs and the gap
  const CageMeasures merged_cage = measure_cage(block.V, block.F, legs.V, legs.F);
  EXPECT_EQ(merged_cage.points_outside, 0);
  EXPECT_LT(built.far_volume_fraction, 0.5 * merged_cage.far_volume_fraction);
  EXPECT_LT(built.volume_ratio, merged_cage.volume_ratio);
  EXPECT_NEAR(built.volume_ratio, r.measures.volume_ratio, 1e-12);
  // The build's own measures are measure_cage's, but for the far volume it skips.
  EXPECT_EQ(r.measures.vertices, built.vertices);
  EXPECT_EQ(r.measures.faces, built.faces);
  EXPECT_EQ(r.measures.components, built.components);
  EXPECT_EQ(r.measures.genus, built.genus);
  EXPECT_EQ(r.measures.points_outside, built.points_outside);
  EXPECT_EQ(r.measures.max_vertex_distance, built.max_vertex_distance);
  EXPECT_EQ(r.measures.far_volume_fraction, 0.0);
}

// --- all frames placed at the reference ----------------------------------------

TEST(BuildCageForSequence, EnclosesEveryFrameAlignedToTheReference) {
  // An "arm" that swings about the body's end while the whole moves rigidly.
  const Mesh body = test::box(0.5, 0.2, 0.2, 5, 2, 2);
  const Mesh arm = translated(test::box(0.4, 0.05, 0.05, 4, 1, 1), {0.95, 0, 0});
  const Mesh shape = concatenate({body, arm});
  const Index T = 6, n = shape.V.rows();
  Sequence seq;
  seq.X.resize(n, 3 * T);
  for (Index t = 0; t < T; ++t) {
    Eigen::MatrixXd P = shape.V;
    const double swing = 0.25 * static_cast<double>(t);
    const Eigen::Matrix3d Rs = Eigen::AngleAxisd(swing, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (Index i = body.V.rows(); i < n; ++i) {
      const Eigen::Vector3d q = shape.V.row(i).transpose() - Eigen::Vector3d(0.55, 0, 0);
      P.row(i) = (Rs * q + Eigen::Vector3d(0.55, 0, 0)).transpose();
    }
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.3 * static_cast<double>(t), Eigen::Vector3d(1, 2, 3).normalized())
            .toRotationMatrix();
    P = (P * R.transpose()).rowwise() + Eigen::RowVector3d(0.7 * static_cast<double>(t), 0.1, 0);
    seq.X.middleCols(3 * t, 3) = P;
  }
  CageGenOptions o;
  o.target_vertices = 120;
  const CageGenResult all = build_cage_for_sequence(seq, shape.F, 0, o);
  EXPECT_EQ(all.enclosed_points, n * T);
  const Eigen::MatrixXd P0 = seq.frame(0);
  expect_valid_cage(all, P0);

  // The last frame, rigidly fitted onto frame 0 (the body is 2/3 of the
  // points, so the fit follows it), must be inside; a cage of the reference
  // alone leaves the swung arm out.
  Eigen::MatrixXd last = seq.frame(T - 1);
  const Eigen::RowVector3d cl = last.colwise().mean(), c0 = P0.colwise().mean();
  const Eigen::Matrix3d H = (last.rowwise() - cl).transpose() * (P0.rowwise() - c0);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
  const Eigen::MatrixXd aligned = ((last.rowwise() - cl) * R.transpose()).rowwise() + c0;
  EXPECT_GT(winding_numbers(all.C, all.CF, aligned).minCoeff(), 0.5);
  const CageGenResult ref = build_cage(P0, shape.F, o);
  EXPECT_LT(winding_numbers(ref.C, ref.CF, aligned).minCoeff(), 0.5);
}

TEST(BuildCageForSequence, RejectsABadReferenceFrame) {
  const Mesh s = test::icosphere(1);
  Sequence seq;
  seq.X = s.V;
  EXPECT_THROW(build_cage_for_sequence(seq, s.F, 1, CageGenOptions{}), InvalidInputError);
  EXPECT_THROW(build_cage_for_sequence(Sequence{}, s.F, 0, CageGenOptions{}), InvalidInputError);
}

// --- real data ---------------------------------------------------------------------

class DatasetCage : public ::testing::TestWithParam<const char*> {};

TEST_P(DatasetCage, EnclosesTheReferenceAndIsTighterThanTheProvidedCage) {
  const std::string dir = test::shared_dataset(GetParam());
  if (dir.empty()) GTEST_SKIP() << "dataset " << GetParam() << " is absent";
  const Mesh ref = read_obj(dir + "/reference.obj");
  const Mesh given = read_obj(dir + "/cage.obj");
  CageGenOptions o;
  o.target_vertices = given.V.rows();
  const CageGenResult r = build_cage(ref.V, ref.F, o);
  expect_valid_cage(r, ref.V);
  EXPECT_LE(r.C.rows(), given.V.rows());
  EXPECT_GE(r.C.rows(), given.V.rows() - 2);
  EXPECT_LT(r.measures.volume, 0.7 * signed_volume(given.V, given.F));
}

TEST(DatasetCageSeparateParts, ChickenPartsStayValid) {
  const std::string dir = test::shared_dataset("chicken-crossing");
  if (dir.empty()) GTEST_SKIP() << "dataset chicken-crossing is absent";
  const Mesh ref = read_obj(dir + "/reference.obj");
  CageGenOptions o;
  o.separate_parts = true;
  const CageGenResult r = build_cage(ref.V, ref.F, o);
  expect_valid_cage(r, ref.V);
}

// docs/benchmarks.md, "The regularized tail grows with the cage": on a
// 2,000-vertex automatic cage of horse-gallop the paper's 20 regularized
// directions leave the cage animation blown up (jitter ratio 28, every frame's
// cage tangled), the default count (5% of the unknowns, 100) a smooth one.
TEST(DatasetLargeCage, HorseGallopsTwoThousandVertexCageAnimationIsSmoothUnderTheDefaultCount) {
  const std::string dir = test::shared_dataset("horse-gallop");
  if (dir.empty()) GTEST_SKIP() << "dataset horse-gallop is absent";
  const Mesh ref = read_obj(dir + "/reference.obj");
  const Sequence seq = read_pc2(dir + "/animation.pc2");
  CageGenOptions g;
  g.target_vertices = 2000;
  const CageGenResult cage = build_cage(ref.V, ref.F, g);
  ASSERT_GT(cage.C.rows(), 1900);
  EncodeOptions o;
  const EncodeResult by_default = encode(seq, cage.C, cage.CF, o);
  o.inversion.spectrum = 20;
  o.compute_validity = false;  // a tangle's validity takes seconds; the jitter tells
  const EncodeResult twenty = encode(seq, cage.C, cage.CF, o);
  EXPECT_EQ(by_default.inverse.regularized_directions, default_spectrum(cage.C.rows()));
  EXPECT_EQ(twenty.inverse.regularized_directions, 20);
  EXPECT_GT(twenty.measures.jitter_ratio, 10.0);
  EXPECT_GT(twenty.measures.edge_stretch_p95, 3.0);
  EXPECT_LT(by_default.measures.jitter_ratio, 1.2);
  EXPECT_LT(by_default.measures.edge_stretch_p95, 1.0);
  EXPECT_LT(by_default.validity.self_intersections_max, 2000);
  EXPECT_LT(by_default.validity.outside_max, 200);
  // The smooth cages cost little accuracy: mean L2 within 15% of the blown-up fit's.
  EXPECT_LT(by_default.measures.l2_mean, 1.15 * twenty.measures.l2_mean);
}

INSTANTIATE_TEST_SUITE_P(SharedData, DatasetCage,
                         ::testing::Values("horse-gallop", "horse-collapse", "elephant-gallop",
                                           "samba", "dance", "elastic-cow", "chicken-crossing"),
                         [](const auto& info) {
                           std::string name = info.param;
                           for (char& c : name)
                             if (c == '-') c = '_';
                           return name;
                         });

}  // namespace
}  // namespace cager
