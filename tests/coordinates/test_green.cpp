// Property tests of Green coordinates (Lipman, Levin, Cohen-Or 2008):
// reproduction of interior points by the vertex and face parts together, the
// vertex part as a partition of unity (the winding number), agreement with
// brute-force quadrature of the defining integrals, similarity invariance
// with scaled face vectors, robustness near faces, edges and vertices,
// exterior behaviour, input rejection and determinism.

#include <cager/coordinates/green.hpp>
#include <cager/errors.hpp>
#include <cager/mesh.hpp>

#include "support/shapes.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

namespace cager {
namespace {

double diagonal(const Eigen::MatrixXd& C) {
  return (C.colwise().maxCoeff() - C.colwise().minCoeff()).norm();
}

// [C; unit normals]: the reference unknowns.
Eigen::MatrixXd unknowns(const Mesh& cage) {
  Eigen::MatrixXd U(cage.V.rows() + cage.F.rows(), 3);
  U << cage.V, unit_face_normals(cage.V, cage.F);
  return U;
}

// Largest |G [C; N] - P|, relative to the cage diagonal.
double reproduction_error(const Eigen::MatrixXd& G, const Mesh& cage, const Eigen::MatrixXd& P) {
  return (G * unknowns(cage) - P).rowwise().norm().maxCoeff() / diagonal(cage.V);
}

// Largest |sum of the vertex part - 1|.
double vertex_sum_error(const Eigen::MatrixXd& G, Index vertices) {
  return (G.leftCols(vertices).rowwise().sum().array() - 1.0).abs().maxCoeff();
}

// A star-shaped, non-convex cage: an icosphere with radial bumps.
Mesh bumpy_sphere() {
  Mesh m = test::icosphere(2);
  for (Index i = 0; i < m.V.rows(); ++i) {
    const Eigen::Vector3d p = m.V.row(i);
    m.V.row(i) *= 1.0 + 0.35 * std::sin(3.0 * p.x()) * std::cos(2.0 * p.y());
  }
  return m;
}

// Random points strictly inside the star-shaped cage: each scales a random
// direction to below the cage's radius in that direction, found by bisection
// on the winding number (which the vertex part of G gives), all points at once.
Eigen::MatrixXd points_inside(const Mesh& cage, double fraction_of_radius, Index n) {
  const Eigen::MatrixXd dirs = test::random_points_in_ball(n, 1.0, 5);
  Eigen::MatrixXd D = dirs.rowwise().normalized();
  Eigen::VectorXd lo = Eigen::VectorXd::Zero(n), hi = Eigen::VectorXd::Constant(n, 10.0);
  for (int it = 0; it < 40; ++it) {
    const Eigen::VectorXd mid = 0.5 * (lo + hi);
    const Eigen::MatrixXd Q = mid.asDiagonal() * D;
    const Eigen::VectorXd winding =
        green_coordinates(cage.V, cage.F, Q).leftCols(cage.V.rows()).rowwise().sum();
    for (Index i = 0; i < n; ++i) (winding(i) > 0.5 ? lo(i) : hi(i)) = mid(i);
  }
  const Eigen::VectorXd radius = fraction_of_radius * lo.cwiseProduct(dirs.rowwise().norm());
  return radius.asDiagonal() * D;
}

TEST(GreenCoordinates, ReproduceInteriorPointsOfConvexCages) {
  for (const Mesh& cage : {test::tetrahedron(), test::cube(), test::icosphere(2),
                           test::box(1.0, 0.5, 2.0, 2, 3, 4)}) {
    // Points inside the cage's inscribed region: the box [-0.3, 0.3]^3 is inside all four.
    const Eigen::MatrixXd P = test::random_points(300, -0.3, 0.3, 11);
    const Eigen::MatrixXd G = green_coordinates(cage.V, cage.F, P);
    ASSERT_EQ(G.rows(), P.rows());
    ASSERT_EQ(G.cols(), cage.V.rows() + cage.F.rows());
    ASSERT_TRUE(G.allFinite());
    EXPECT_LT(vertex_sum_error(G, cage.V.rows()), 1e-12);
    EXPECT_LT(reproduction_error(G, cage, P), 1e-12);
  }
}

TEST(GreenCoordinates, ReproduceInteriorPointsOfNonConvexCage) {
  const Mesh cage = bumpy_sphere();
  const Eigen::MatrixXd P = points_inside(cage, 0.98, 200);
  const Eigen::MatrixXd G = green_coordinates(cage.V, cage.F, P);
  EXPECT_LT(vertex_sum_error(G, cage.V.rows()), 1e-12);
  EXPECT_LT(reproduction_error(G, cage, P), 1e-12);
}

TEST(GreenCoordinates, FacePartIsPositiveAndVertexPartSumsToWindingNumber) {
  const Mesh cage = test::icosphere(1);
  // Inside: psi_j = (1/4π) ∫ 1/|ξ - p| > 0.
  const Eigen::MatrixXd inside = test::random_points_in_ball(100, 0.9, 3);
  const Eigen::MatrixXd Gi = green_coordinates(cage.V, cage.F, inside);
  EXPECT_GT(Gi.rightCols(cage.F.rows()).minCoeff(), 0.0);
  // Outside: the vertex part sums to 0 and Green's identity reproduces 0.
  Eigen::MatrixXd outside = test::random_points_in_ball(100, 1.0, 4);
  for (Index i = 0; i < outside.rows(); ++i)
    outside.row(i) = (1.5 + outside.row(i).norm()) * outside.row(i).normalized();
  const Eigen::MatrixXd Go = green_coordinates(cage.V, cage.F, outside);
  EXPECT_LT(Go.leftCols(cage.V.rows()).rowwise().sum().cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((Go * unknowns(cage)).rowwise().norm().maxCoeff(), 1e-12);
}

// The defining integrals by brute force: the midpoint rule on a fine
// subdivision of every face, for a point well inside the cage.
Eigen::RowVectorXd quadrature_row(const Mesh& cage, const Eigen::Vector3d& p, int k) {
  const Index nv = cage.V.rows();
  Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nv + cage.F.rows());
  const Eigen::MatrixXd N = unit_face_normals(cage.V, cage.F);
  for (Index j = 0; j < cage.F.rows(); ++j) {
    const Eigen::Vector3d x0 = cage.V.row(cage.F(j, 0)), x1 = cage.V.row(cage.F(j, 1)),
                          x2 = cage.V.row(cage.F(j, 2));
    const Eigen::Vector3d n = N.row(j);
    const double cell_area = 0.5 * (x1 - x0).cross(x2 - x0).norm() / (k * k);
    // Sub-triangle centroids in barycentric coordinates (upward and downward ones).
    for (int a = 0; a < k; ++a)
      for (int b = 0; a + b < k; ++b)
        for (int up = 0; up < (a + b + 1 < k ? 2 : 1); ++up) {
          const double u = (up == 0 ? a + 1.0 / 3.0 : a + 2.0 / 3.0) / k;
          const double v = (up == 0 ? b + 1.0 / 3.0 : b + 2.0 / 3.0) / k;
          const double g[3] = {1.0 - u - v, u, v};
          const Eigen::Vector3d xi = g[0] * x0 + g[1] * x1 + g[2] * x2;
          const Eigen::Vector3d d = xi - p;
          const double r = d.norm();
          const double dgdn = d.dot(n) / (4 * std::numbers::pi * r * r * r);
          for (int l = 0; l < 3; ++l) row(cage.F(j, l)) += g[l] * dgdn * cell_area;
          row(nv + j) += cell_area / (4 * std::numbers::pi * r);
        }
  }
  return row;
}

TEST(GreenCoordinates, MatchQuadratureOfTheDefiningIntegrals) {
  const Mesh cage = test::tetrahedron();
  const Eigen::Vector3d p(0.1, -0.2, 0.15);
  const Eigen::MatrixXd G = green_coordinates(cage.V, cage.F, p.transpose());
  const Eigen::RowVectorXd Q = quadrature_row(cage, p, 300);
  // Midpoint rule: error O(1/k^2) of smooth integrands.
  EXPECT_LT((G.row(0) - Q).cwiseAbs().maxCoeff(), 1e-5) << G << "\n" << Q;
  // A sign error on either part would be of order 1.
  EXPECT_GT(G.row(0).cwiseAbs().minCoeff(), 1e-2);
}

TEST(GreenCoordinates, SimilarityWithScaledFaceVectorsMapsThePoints) {
  // Conformality: x -> s R x + t maps every interior point when the face
  // vectors become s R n (their scale factor is s).
  const Mesh cage = test::icosphere(2);
  const Eigen::MatrixXd P = test::random_points_in_ball(200, 0.95, 8);
  const Eigen::MatrixXd G = green_coordinates(cage.V, cage.F, P);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -1).normalized()).matrix();
  const double s = 2.5;
  const Eigen::RowVector3d t(0.3, -1.0, 4.0);
  Eigen::MatrixXd U(cage.V.rows() + cage.F.rows(), 3);
  U.topRows(cage.V.rows()) = ((s * cage.V * R.transpose()).rowwise() + t);
  U.bottomRows(cage.F.rows()) = s * unit_face_normals(cage.V, cage.F) * R.transpose();
  const Eigen::MatrixXd expected = (s * P * R.transpose()).rowwise() + t;
  EXPECT_LT((G * U - expected).rowwise().norm().maxCoeff() / (s * diagonal(cage.V)), 1e-12);
  // The unit normals of the transformed cage are R n: the scale must come
  // from the face vectors, so unit normals reproduce the wrong points.
  U.bottomRows(cage.F.rows()) /= s;
  EXPECT_GT((G * U - expected).rowwise().norm().maxCoeff() / (s * diagonal(cage.V)), 1e-3);
}

TEST(GreenCoordinates, ReproduceNearFacesEdgesAndVertices) {
  const Mesh cage = bumpy_sphere();
  const double diag = diagonal(cage.V);
  const Eigen::MatrixXd N = unit_face_normals(cage.V, cage.F);
  std::vector<Eigen::Vector3d> points;
  for (double d : {1e-3, 1e-6, 1e-9}) {
    for (Index j = 0; j < cage.F.rows(); j += 7) {
      const Eigen::Vector3d x0 = cage.V.row(cage.F(j, 0)), x1 = cage.V.row(cage.F(j, 1)),
                            x2 = cage.V.row(cage.F(j, 2));
      const Eigen::Vector3d n = N.row(j);
      // Face interior, edge midpoint and vertex, each moved inward by d * diag.
      // A small tangential offset keeps the edge and vertex points inside the
      // cage at convex and concave spots alike: move along -n and toward the centroid.
      const Eigen::Vector3d centroid = (x0 + x1 + x2) / 3.0;
      for (const Eigen::Vector3d& q : {centroid, Eigen::Vector3d(0.5 * (x0 + x1)), x0}) {
        const Eigen::Vector3d p = q + 1e-2 * (centroid - q) - d * diag * n;
        points.push_back(p);
      }
    }
  }
  Eigen::MatrixXd P(static_cast<Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) P.row(static_cast<Index>(i)) = points[i];
  // Keep only those the winding number puts inside (edge and vertex points of
  // concave spots may cross a neighbouring face).
  const Eigen::MatrixXd G_all = green_coordinates(cage.V, cage.F, P);
  std::vector<Index> inside;
  for (Index i = 0; i < P.rows(); ++i)
    if (G_all.row(i).head(cage.V.rows()).sum() > 0.5) inside.push_back(i);
  ASSERT_GT(inside.size(), points.size() / 2);
  const Eigen::MatrixXd Pin = P(inside, Eigen::all);
  const Eigen::MatrixXd G = G_all(inside, Eigen::all);
  ASSERT_TRUE(G.allFinite());
  EXPECT_LT(vertex_sum_error(G, cage.V.rows()), 1e-9);
  EXPECT_LT(reproduction_error(G, cage, Pin), 1e-9);
}

TEST(GreenCoordinates, NormalsAreUnitAndOutward) {
  const Mesh cage = test::box(1.0, 2.0, 3.0, 2, 1, 3);
  ASSERT_GT(signed_volume(cage.V, cage.F), 0.0);
  const Eigen::MatrixXd N = unit_face_normals(cage.V, cage.F);
  ASSERT_EQ(N.rows(), cage.F.rows());
  for (Index j = 0; j < N.rows(); ++j) {
    EXPECT_NEAR(N.row(j).norm(), 1.0, 1e-14);
    const Eigen::RowVector3d centroid =
        (cage.V.row(cage.F(j, 0)) + cage.V.row(cage.F(j, 1)) + cage.V.row(cage.F(j, 2))) / 3.0;
    EXPECT_GT(N.row(j).dot(centroid), 0.0);  // the box is centred at the origin
  }
}

TEST(GreenCoordinates, RejectBadInput) {
  const Mesh cage = test::cube();
  const Eigen::MatrixXd P = Eigen::MatrixXd::Zero(2, 3);
  EXPECT_THROW(green_coordinates(cage.V.leftCols(2), cage.F, P), InvalidInputError);
  EXPECT_THROW(green_coordinates(cage.V, cage.F, Eigen::MatrixXd::Zero(2, 2)), InvalidInputError);
  Eigen::MatrixXi bad = cage.F;
  bad(0, 0) = 99;
  EXPECT_THROW(green_coordinates(cage.V, bad, P), InvalidInputError);
  bad = cage.F;
  bad(0, 1) = bad(0, 0);  // zero-area face
  EXPECT_THROW(green_coordinates(cage.V, bad, P), InvalidInputError);
  Eigen::MatrixXd nan_points = P;
  nan_points(1, 2) = std::nan("");
  EXPECT_THROW(green_coordinates(cage.V, cage.F, nan_points), InvalidInputError);
}

TEST(GreenCoordinates, ProgressCanCancel) {
  const Mesh cage = test::cube();
  const Eigen::MatrixXd P = test::random_points(10, -0.5, 0.5);
  GreenOptions options;
  options.progress = [](std::string_view, double) { return false; };
  EXPECT_THROW(green_coordinates(cage.V, cage.F, P, options), Cancelled);
}

TEST(GreenCoordinates, DeterministicAcrossThreadCounts) {
  const Mesh cage = test::icosphere(2);
  const Eigen::MatrixXd P = test::random_points_in_ball(3000, 0.9, 9);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const Eigen::MatrixXd G1 = green_coordinates(cage.V, cage.F, P);
  omp_set_num_threads(std::max(2, saved));
  const Eigen::MatrixXd G2 = green_coordinates(cage.V, cage.F, P);
  omp_set_num_threads(saved);
  EXPECT_EQ((G1 - G2).cwiseAbs().maxCoeff(), 0.0);
}

// The standard Green deformation (Lipman et al. 2008, section 4.2): face
// vectors recomputed from the deformed cage, normal times stretch factor.

TEST(GreenDeformation, ReferenceCageGivesUnitNormalsAndReproducesThePoints) {
  const Mesh cage = bumpy_sphere();
  const Eigen::MatrixXd P = points_inside(cage, 0.95, 200);
  const Eigen::MatrixXd N = green_face_vectors(cage.V, cage.F, cage.V);
  EXPECT_LT((N - unit_face_normals(cage.V, cage.F)).cwiseAbs().maxCoeff(), 1e-14);
  // Linear precision from the vertices alone.
  const Eigen::MatrixXd U = green_unknowns(cage.V, cage.F, cage.V);
  ASSERT_EQ(U.rows(), cage.V.rows() + cage.F.rows());
  const Eigen::MatrixXd G = green_coordinates(cage.V, cage.F, P);
  EXPECT_LT((G * U - P).rowwise().norm().maxCoeff() / diagonal(cage.V), 1e-12);
}

TEST(GreenDeformation, StretchFactorOfAKnownFaceDeformation) {
  // A right triangle stretched by a and b along its legs: s = sqrt((a^2 + b^2) / 2).
  const Mesh cage = test::cube();
  const double a = 3.0, b = 0.5;
  const Eigen::MatrixXd C = cage.V * Eigen::Vector3d(a, b, 1.0).asDiagonal();
  const Eigen::MatrixXd N = green_face_vectors(cage.V, cage.F, C);
  const Eigen::MatrixXd n = unit_face_normals(C, cage.F);
  for (Index j = 0; j < cage.F.rows(); ++j) {
    // Faces of the z = +-1 sides see both stretches; those of x = +-1 see b and 1; y = +-1, a and 1.
    const Eigen::Vector3d normal = n.row(j).transpose();
    const double expected = std::abs(normal.z()) > 0.5   ? std::sqrt((a * a + b * b) / 2.0)
                            : std::abs(normal.x()) > 0.5 ? std::sqrt((b * b + 1.0) / 2.0)
                                                         : std::sqrt((a * a + 1.0) / 2.0);
    EXPECT_NEAR(N.row(j).norm(), expected, 1e-14) << "face " << j;
    EXPECT_NEAR(N.row(j).dot(n.row(j)), N.row(j).norm(), 1e-14) << "face " << j;  // along the normal
  }
}

TEST(GreenDeformation, SimilarityOfTheCageMapsThePointsExactly) {
  // Conformality: a cage moved by x -> s R x + t moves every interior point
  // the same way, the face vectors coming from the moved cage alone.
  const Mesh bumpy = bumpy_sphere(), box = test::box(1.0, 0.5, 2.0, 2, 3, 4);
  const std::vector<std::pair<Mesh, Eigen::MatrixXd>> cases = {
      {bumpy, points_inside(bumpy, 0.95, 150)}, {box, test::random_points(150, -0.45, 0.45, 4)}};
  for (const auto& [cage, P] : cases) {
    const Eigen::MatrixXd G = green_coordinates(cage.V, cage.F, P);
    const Index T = 4;
    Eigen::MatrixXd cages(cage.V.rows(), 3 * T), expected(P.rows(), 3 * T);
    for (Index t = 0; t < T; ++t) {
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(0.6 * static_cast<double>(t + 1), Eigen::Vector3d(1, -2, 0.5).normalized()).matrix();
      const double s = std::pow(2.2, static_cast<double>(t) - 1.5);  // 0.31 .. 3.3
      const Eigen::RowVector3d shift(0.4 * static_cast<double>(t), -1.0, 2.0);
      cages.middleCols(3 * t, 3) = (s * cage.V * R.transpose()).rowwise() + shift;
      expected.middleCols(3 * t, 3) = (s * P * R.transpose()).rowwise() + shift;
      const Eigen::MatrixXd N = green_face_vectors(cage.V, cage.F, cages.middleCols(3 * t, 3));
      EXPECT_LT((N.rowwise().norm().array() - s).abs().maxCoeff(), 1e-13 * s);  // stretch = scale
    }
    const Eigen::MatrixXd Q = G * green_unknowns(cage.V, cage.F, cages);
    for (Index t = 0; t < T; ++t) {
      const double s = std::pow(2.2, static_cast<double>(t) - 1.5);
      EXPECT_LT((Q.middleCols(3 * t, 3) - expected.middleCols(3 * t, 3)).rowwise().norm().maxCoeff() /
                    (s * diagonal(cage.V)),
                1e-12)
          << "frame " << t;
    }
  }
}

TEST(GreenDeformation, NonConformalMapIsNotTheAffineImage) {
  // Green coordinates are not affine invariant: an anisotropic stretch moves
  // the points off the stretched points (what makes the similarity test above
  // a test), while keeping them finite.
  const Mesh cage = test::icosphere(2);
  const Eigen::MatrixXd P = test::random_points_in_ball(100, 0.8, 2);
  const Eigen::Matrix3d A = Eigen::Vector3d(2.0, 1.0, 0.5).asDiagonal();
  const Eigen::MatrixXd Q =
      green_coordinates(cage.V, cage.F, P) * green_unknowns(cage.V, cage.F, cage.V * A);
  ASSERT_TRUE(Q.allFinite());
  EXPECT_GT((Q - P * A).rowwise().norm().maxCoeff() / diagonal(cage.V), 1e-3);
}

TEST(GreenDeformation, RejectBadInput) {
  const Mesh cage = test::cube();
  EXPECT_THROW(green_face_vectors(cage.V, cage.F, cage.V.topRows(7)), InvalidInputError);
  Eigen::MatrixXd flat = cage.V;
  flat.col(2).setZero();  // the side faces lose their area
  EXPECT_THROW(green_face_vectors(cage.V, cage.F, flat), InvalidInputError);
  Eigen::MatrixXd nan = cage.V;
  nan(2, 1) = std::nan("");
  EXPECT_THROW(green_face_vectors(cage.V, cage.F, nan), InvalidInputError);
  EXPECT_THROW(green_unknowns(cage.V, cage.F, Eigen::MatrixXd::Zero(8, 4)), InvalidInputError);
  EXPECT_THROW(green_unknowns(cage.V, cage.F, Eigen::MatrixXd::Zero(7, 3)), InvalidInputError);
}

}  // namespace
}  // namespace cager
