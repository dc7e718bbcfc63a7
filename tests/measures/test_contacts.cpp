// Contacts: two boxes that touch and part are found, across the gap only;
// a rigid motion, a pair through the solid and a surface that stretches are not.

#include <cager/errors.hpp>
#include <cager/measures/contacts.hpp>
#include <cager/mesh.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <omp.h>

#include <algorithm>
#include <limits>
#include <vector>

namespace cager {
namespace {

/// Two unit cubes, subdivided 10 times per side, facing each other across a
/// gap of 0.01 along x (A left, B right); B's points are the second half.
Mesh two_boxes() {
  const Mesh b = test::box(0.5, 0.5, 0.5, 10, 10, 10);
  Mesh m;
  const Index n = b.V.rows();
  m.V.resize(2 * n, 3);
  m.V.topRows(n) = b.V.rowwise() + Eigen::RowVector3d(-0.505, 0, 0);
  m.V.bottomRows(n) = b.V.rowwise() + Eigen::RowVector3d(0.505, 0, 0);
  m.F.resize(2 * b.F.rows(), 3);
  m.F.topRows(b.F.rows()) = b.F;
  m.F.bottomRows(b.F.rows()) = b.F.array() + static_cast<int>(n);
  return m;
}

/// T frames of the two boxes: B moves by `step` times the frame number.
Eigen::MatrixXd parting(const Mesh& m, Index T, const Eigen::RowVector3d& step) {
  const Index n = m.V.rows() / 2;
  Eigen::MatrixXd X(m.V.rows(), 3 * T);
  for (Index t = 0; t < T; ++t) {
    X.middleCols(3 * t, 3) = m.V;
    X.block(n, 3 * t, n, 3).rowwise() += static_cast<double>(t) * step;
  }
  return X;
}

TEST(Contacts, TwoBoxesThatPartTouchAcrossTheGapOnly) {
  const Mesh m = two_boxes();
  const Index n = m.V.rows() / 2;
  const ContactResult r = find_contacts(m.V, m.F, parting(m, 5, {0.1, 0, 0}));
  // The facing sides' 11 x 11 grid points, each with the one opposite it
  // (their neighbours, 0.1 along the face, are farther than 1% of the diagonal).
  ASSERT_EQ(r.pairs.size(), 121u);
  for (const ContactPair& p : r.pairs) {
    EXPECT_LT(p.i, n);
    EXPECT_GE(p.j, n);
    EXPECT_NEAR(m.V(p.i, 0), -0.005, 1e-12);
    EXPECT_NEAR(m.V(p.j, 0), 0.005, 1e-12);
    EXPECT_NEAR(p.rest, 0.01, 1e-12);
    EXPECT_NEAR(p.widest, 0.41, 1e-12);
    EXPECT_EQ(p.frame, 4);
  }
  // One place: the facing points are 0.1 apart, within 5% of the diagonal.
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_EQ(r.regions[0].pairs, 121);
  EXPECT_EQ(r.regions[0].points, 242);
  EXPECT_NEAR(r.regions[0].closest, 0.01, 1e-12);
  EXPECT_EQ(r.region_of_pair.size(), r.pairs.size());
  EXPECT_GE(r.moving_apart, 121);
  EXPECT_NEAR(r.diagonal, bounding_box_diagonal(m.V), 1e-15);
}

TEST(Contacts, ARigidMotionOfTheWholeHasNone) {
  const Mesh m = two_boxes();
  const Index T = 4;
  Eigen::MatrixXd X(m.V.rows(), 3 * T);
  for (Index t = 0; t < T; ++t) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7 * static_cast<double>(t), Eigen::Vector3d(1, 2, 3).normalized())
                                  .toRotationMatrix();
    X.middleCols(3 * t, 3) = (m.V * R.transpose()).rowwise() + Eigen::RowVector3d(3.0 * t, -1.0, 2.0);
  }
  const ContactResult r = find_contacts(m.V, m.F, X);
  EXPECT_EQ(r.close_pairs, 121);  // the gap's pairs are close...
  EXPECT_EQ(r.moving_apart, 0);   // ...and stay so
  EXPECT_TRUE(r.pairs.empty());
  EXPECT_TRUE(r.regions.empty());
}

TEST(Contacts, PairsThroughTheSolidAreNotContactsUnlessThereAreNoFaces) {
  // A plate 0.01 thick that thickens to 0.2: its top and bottom points part,
  // with the solid between them; the side faces' pairs have their chord on
  // the surface (winding number 1/2, 1/4 at the plate's corners).
  const Mesh plate = test::box(0.5, 0.5, 0.005, 10, 10, 1);
  const Index T = 3;
  Eigen::MatrixXd X(plate.V.rows(), 3 * T);
  for (Index t = 0; t < T; ++t) {
    X.middleCols(3 * t, 3) = plate.V;
    X.col(3 * t + 2) *= 1.0 + 19.0 * static_cast<double>(t) / static_cast<double>(T - 1);
  }
  const ContactResult solid = find_contacts(plate.V, plate.F, X);
  EXPECT_GE(solid.moving_apart, 121);
  EXPECT_TRUE(solid.pairs.empty());
  const ContactResult cloud = find_contacts(plate.V, Eigen::MatrixXi(0, 3), X);
  EXPECT_EQ(cloud.pairs.size(), static_cast<std::size_t>(cloud.moving_apart));
  EXPECT_GE(cloud.pairs.size(), 121u);
}

TEST(Contacts, AStretchOfTheSurfaceIsNotAContact) {
  // The whole shape grows 3 times: neighbours' distances grow by twice at
  // most 1% of the diagonal, below 5% of it.
  const Mesh m = two_boxes();
  Eigen::MatrixXd X(m.V.rows(), 6);
  X << m.V, 3.0 * m.V;
  const ContactResult r = find_contacts(m.V, m.F, X);
  EXPECT_EQ(r.moving_apart, 0);
  EXPECT_TRUE(r.pairs.empty());
}

TEST(Contacts, AskingAboutOnePointGivesItsPairsOfTheWhole) {
  const Mesh m = two_boxes();
  const Eigen::MatrixXd X = parting(m, 4, {0.05, 0.2, 0});
  const ContactResult all = find_contacts(m.V, m.F, X);
  ASSERT_FALSE(all.pairs.empty());
  const Index point = all.pairs[all.pairs.size() / 2].j;
  ContactOptions o;
  o.points = {point};
  const ContactResult one = find_contacts(m.V, m.F, X, o);
  std::vector<ContactPair> expected;
  for (const ContactPair& p : all.pairs)
    if (p.i == point || p.j == point) expected.push_back(p);
  ASSERT_EQ(one.pairs.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(one.pairs[k].i, expected[k].i);
    EXPECT_EQ(one.pairs[k].j, expected[k].j);
    EXPECT_EQ(one.pairs[k].widest, expected[k].widest);
  }
  const ContactPair w = widest_contact_of(all, point);
  EXPECT_EQ(w.i, expected.front().i);
  EXPECT_EQ(w.j, expected.front().j);
  EXPECT_EQ(widest_contact_of(all, 0).i, -1);  // a corner of A, far from B
}

TEST(Contacts, TheSameWhateverTheThreadCount) {
  const Mesh m = two_boxes();
  const Eigen::MatrixXd X = parting(m, 6, {0.03, 0.05, -0.02});
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const ContactResult one = find_contacts(m.V, m.F, X);
  omp_set_num_threads(std::max(2, threads));
  const ContactResult many = find_contacts(m.V, m.F, X);
  omp_set_num_threads(threads);
  ASSERT_EQ(one.pairs.size(), many.pairs.size());
  for (std::size_t k = 0; k < one.pairs.size(); ++k) {
    EXPECT_EQ(one.pairs[k].i, many.pairs[k].i);
    EXPECT_EQ(one.pairs[k].j, many.pairs[k].j);
    EXPECT_EQ(one.pairs[k].widest, many.pairs[k].widest);
    EXPECT_EQ(one.region_of_pair[k], many.region_of_pair[k]);
  }
}

TEST(Contacts, BadInputIsRefused) {
  const Mesh m = two_boxes();
  const Eigen::MatrixXd X = parting(m, 2, {0.1, 0, 0});
  EXPECT_THROW(find_contacts(m.V, m.F, X.topRows(10)), InvalidInputError);
  EXPECT_THROW(find_contacts(m.V, m.F, X.leftCols(4)), InvalidInputError);
  Eigen::MatrixXi bad = m.F;
  bad(0, 0) = static_cast<int>(m.V.rows());
  EXPECT_THROW(find_contacts(m.V, bad, X), InvalidInputError);
  for (const double near : {0.0, -1.0, std::numeric_limits<double>::infinity()}) {
    ContactOptions o;
    o.near = near;
    EXPECT_THROW(find_contacts(m.V, m.F, X, o), InvalidInputError);
  }
  ContactOptions o;
  o.points = {m.V.rows()};
  EXPECT_THROW(find_contacts(m.V, m.F, X, o), InvalidInputError);
  Eigen::MatrixXd nan = X;
  nan(3, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(find_contacts(m.V, m.F, nan), InvalidInputError);
}

}  // namespace
}  // namespace cager
