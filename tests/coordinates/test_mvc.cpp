// Property tests of mean value coordinates (Ju, Schaefer, Warren 2005):
// partition of unity, linear precision inside, outside and on the cage,
// interpolation on the boundary, positivity in convex cages, invariance,
// continuity, input rejection and determinism.

#include <cager/coordinates/mvc.hpp>
#include <cager/errors.hpp>

#include "support/shapes.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <omp.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace cager {
namespace {

double diagonal(const Eigen::MatrixXd& C) {
  return (C.colwise().maxCoeff() - C.colwise().minCoeff()).norm();
}

// Largest |row sum - 1|.
double sum_error(const Eigen::MatrixXd& W) {
  return (W.rowwise().sum().array() - 1.0).abs().maxCoeff();
}

// Largest |W C - P| over points, relative to the cage diagonal.
double linear_error(const Eigen::MatrixXd& W, const Mesh& cage, const Eigen::MatrixXd& P) {
  return (W * cage.V - P).rowwise().norm().maxCoeff() / diagonal(cage.V);
}

void expect_partition_and_precision(const Mesh& cage, const Eigen::MatrixXd& P,
                                    double precision = 1e-9) {
  const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, P);
  ASSERT_EQ(W.rows(), P.rows());
  ASSERT_EQ(W.cols(), cage.V.rows());
  ASSERT_TRUE(W.allFinite());
  EXPECT_LT(sum_error(W), 1e-12);
  EXPECT_LT(linear_error(W, cage, P), precision);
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

// Random points on the faces of the cage (barycentric combinations), with the
// face and the barycentric coordinates used.
struct FacePoints {
  Eigen::MatrixXd P;
  std::vector<Index> face;
  Eigen::MatrixXd lambda;
};

FacePoints face_points(const Mesh& cage, Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  std::uniform_int_distribution<Index> pick(0, cage.F.rows() - 1);
  FacePoints out{Eigen::MatrixXd(n, 3), std::vector<Index>(static_cast<std::size_t>(n)),
                 Eigen::MatrixXd(n, 3)};
  for (Index i = 0; i < n; ++i) {
    const Index t = pick(rng);
    Eigen::Vector3d l(u(rng), u(rng), u(rng));
    l /= l.sum();
    out.face[static_cast<std::size_t>(i)] = t;
    out.lambda.row(i) = l.transpose();
    out.P.row(i).setZero();
    for (int k = 0; k < 3; ++k) out.P.row(i) += l[k] * cage.V.row(cage.F(t, k));
  }
  return out;
}

Eigen::Vector3d face_normal(const Mesh& cage, Index t) {
  const Eigen::Vector3d a = cage.V.row(cage.F(t, 0)), b = cage.V.row(cage.F(t, 1)),
                        c = cage.V.row(cage.F(t, 2));
  return (b - a).cross(c - a).normalized();
}

TEST(Mvc, PartitionOfUnityAndLinearPrecisionInside) {
  expect_partition_and_precision(test::icosphere(2), test::random_points_in_ball(400, 0.98, 3));
  expect_partition_and_precision(test::tetrahedron(), test::random_points_in_ball(200, 0.55, 4));
  expect_partition_and_precision(test::box(1.0, 2.0, 0.5, 2, 3, 1),
                                 test::random_points(300, -0.49, 0.49, 5));
  expect_partition_and_precision(bumpy_sphere(), test::random_points_in_ball(400, 0.6, 6));
}

TEST(Mvc, LinearPrecisionOutsideFarAndNear) {
  // Far: a shell well outside, up to 50 cage sizes away.
  Eigen::MatrixXd far = test::random_points_in_ball(300, 1.0, 7);
  for (Index i = 0; i < far.rows(); ++i)
    far.row(i) = far.row(i).normalized() * (2.0 + 100.0 * std::abs(far(i, 0)));
  expect_partition_and_precision(test::cube(), far);
  expect_partition_and_precision(test::icosphere(1), far);
  expect_partition_and_precision(bumpy_sphere(), far);

  // Near: just outside faces of the cube, at heights from 1e-2 down to 1e-8.
  const Mesh cube = test::cube();
  FacePoints fp = face_points(cube, 200, 8);
  for (Index i = 0; i < fp.P.rows(); ++i) {
    const double height = std::pow(10.0, -2.0 - static_cast<double>(i % 7));
    fp.P.row(i) += height * face_normal(cube, fp.face[static_cast<std::size_t>(i)]).transpose();
  }
  expect_partition_and_precision(cube, fp.P);
  // Near the non-convex cage, in its concavities too.
  const Mesh bumpy = bumpy_sphere();
  FacePoints bp = face_points(bumpy, 200, 9);
  for (Index i = 0; i < bp.P.rows(); ++i) {
    const double height = std::pow(10.0, -2.0 - static_cast<double>(i % 7));
    bp.P.row(i) += height * face_normal(bumpy, bp.face[static_cast<std::size_t>(i)]).transpose();
  }
  expect_partition_and_precision(bumpy, bp.P);
}

TEST(Mvc, OnFacesGivesTheFaceBarycentricCoordinates) {
  for (const Mesh& cage : {test::cube(), test::icosphere(1), bumpy_sphere()}) {
    const FacePoints fp = face_points(cage, 100, 10);
    const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, fp.P);
    EXPECT_LT(sum_error(W), 1e-12);
    EXPECT_LT(linear_error(W, cage, fp.P), 1e-12);
    for (Index i = 0; i < fp.P.rows(); ++i) {
      Eigen::RowVectorXd expected = Eigen::RowVectorXd::Zero(cage.V.rows());
      const Index t = fp.face[static_cast<std::size_t>(i)];
      for (int k = 0; k < 3; ++k) expected[cage.F(t, k)] = fp.lambda(i, k);
      EXPECT_LT((W.row(i) - expected).cwiseAbs().maxCoeff(), 1e-12) << "point " << i;
    }
  }
}

TEST(Mvc, OnEdgesInterpolatesLinearly) {
  const Mesh cage = test::icosphere(1);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.01, 0.99);
  const Index n = 100;
  Eigen::MatrixXd P(n, 3);
  std::vector<std::array<Index, 2>> ends;
  std::vector<double> ts;
  for (Index i = 0; i < n; ++i) {
    const Index t = i % cage.F.rows();
    const Index a = cage.F(t, i % 3), b = cage.F(t, (i + 1) % 3);
    const double s = u(rng);
    P.row(i) = (1.0 - s) * cage.V.row(a) + s * cage.V.row(b);
    ends.push_back({a, b});
    ts.push_back(s);
  }
  const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, P);
  EXPECT_LT(sum_error(W), 1e-12);
  EXPECT_LT(linear_error(W, cage, P), 1e-12);
  for (Index i = 0; i < n; ++i) {
    Eigen::RowVectorXd expected = Eigen::RowVectorXd::Zero(cage.V.rows());
    expected[ends[static_cast<std::size_t>(i)][0]] = 1.0 - ts[static_cast<std::size_t>(i)];
    expected[ends[static_cast<std::size_t>(i)][1]] = ts[static_cast<std::size_t>(i)];
    EXPECT_LT((W.row(i) - expected).cwiseAbs().maxCoeff(), 1e-12) << "point " << i;
  }
}

TEST(Mvc, AtVerticesGivesUnitWeights) {
  for (const Mesh& cage : {test::cube(), test::icosphere(2), test::tetrahedron()}) {
    const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, cage.V);
    EXPECT_EQ(W, Eigen::MatrixXd::Identity(cage.V.rows(), cage.V.rows()));
  }
}

TEST(Mvc, NearVerticesAndEdgesKeepsLinearPrecision) {
  // Distances from 1e-3 down to 1e-9 of the diagonal, in random directions:
  // the cases where the spherical triangles degenerate.
  const Mesh cage = test::cube();
  std::mt19937 rng(12);
  std::normal_distribution<double> g;
  const Index n = 280;
  Eigen::MatrixXd P(n, 3);
  for (Index i = 0; i < n; ++i) {
    const Index t = i % cage.F.rows();
    const Eigen::RowVector3d a = cage.V.row(cage.F(t, 0)), b = cage.V.row(cage.F(t, 1));
    const Eigen::RowVector3d base = (i % 2 == 0) ? a : Eigen::RowVector3d(0.3 * a + 0.7 * b);
    const double dist = std::pow(10.0, -3.0 - static_cast<double>((i / 2) % 7));
    P.row(i) = base + dist * Eigen::RowVector3d(g(rng), g(rng), g(rng)).normalized();
  }
  expect_partition_and_precision(cage, P);
}

TEST(Mvc, InThePlaneOfAFaceOutsideIt) {
  // The cube's z = 1 faces' plane, outside the cube; and the planes of
  // subdivided box faces, where neighbouring coplanar faces see the point.
  Eigen::MatrixXd P(6, 3);
  P << 2.0, 0.3, 1.0, -1.5, -3.0, 1.0, 0.2, 1.7, -1.0, 1.0, 1.0 + 1e-3, 0.4, 3.0, 3.0, 1.0,
      1.0 + 1e-6, -0.2, 1.0;
  expect_partition_and_precision(test::cube(), P);
  expect_partition_and_precision(test::box(1, 1, 1, 3, 3, 3), P);
}

TEST(Mvc, NearThePlaneOfAFaceOutsideIt) {
  // Heights 1e-14 to 1e-2 above the plane of a face, away from it: the face's
  // contribution is a ratio of vanishing terms there.
  std::vector<double> heights;
  for (int e = 2; e <= 14; ++e) heights.push_back(std::pow(10.0, -e));
  Eigen::MatrixXd P(2 * static_cast<Index>(heights.size()), 3);
  for (std::size_t k = 0; k < heights.size(); ++k) {
    P.row(2 * static_cast<Index>(k)) << 2.0, 0.3, 1.0 + heights[k];
    P.row(2 * static_cast<Index>(k) + 1) << 1.3, -0.5, 1.0 - heights[k];
  }
  expect_partition_and_precision(test::cube(), P);
  expect_partition_and_precision(test::box(1, 1, 1, 3, 3, 3), P);

  // The coordinates are smooth across the plane there, so the weights approach
  // the in-plane ones linearly in the height: |W(h) - W(0)| = O(h). (Evaluated
  // directly, the face's term has round-off of order 1e-16 / h.)
  for (const Mesh& cage : {test::cube(), test::box(1, 1, 1, 3, 3, 3)}) {
    for (const Eigen::RowVector3d& base :
         {Eigen::RowVector3d(2.0, 0.3, 1.0), Eigen::RowVector3d(2.2, 0.3, 1.0),
          Eigen::RowVector3d(1.3, -0.5, 1.0), Eigen::RowVector3d(-1.1, 1.7, 1.0)}) {
      Eigen::MatrixXd Q(15, 3);
      Q.row(0) = base;
      for (int k = 0; k < 7; ++k) {
        const double h = std::pow(10.0, -3 - k);
        Q.row(1 + 2 * k) = base + Eigen::RowVector3d(0, 0, h);
        Q.row(2 + 2 * k) = base - Eigen::RowVector3d(0, 0, h);
      }
      const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, Q);
      for (int k = 0; k < 7; ++k) {
        const double h = std::pow(10.0, -3 - k);
        for (const int r : {1 + 2 * k, 2 + 2 * k})
          EXPECT_LT((W.row(r) - W.row(0)).cwiseAbs().maxCoeff(), 10.0 * h + 1e-12)
              << "height " << h << " at " << base;
      }
    }
  }
}

TEST(Mvc, PositiveInsideConvexCages) {
  for (const Mesh& cage : {test::cube(), test::icosphere(2), test::tetrahedron()}) {
    const Eigen::MatrixXd P = test::random_points_in_ball(300, 0.5, 13);
    const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, P);
    EXPECT_GT(W.minCoeff(), 0.0);
  }
}

TEST(Mvc, NotAllPositiveOutside) {
  // Outside, mean value coordinates take both signs: guards against an
  // implementation that clamps or takes absolute values.
  Eigen::MatrixXd P(1, 3);
  P << 3.0, 0.2, 0.1;
  const Mesh cube = test::cube();
  const Eigen::MatrixXd W = mean_value_coordinates(cube.V, cube.F, P);
  EXPECT_LT(W.minCoeff(), 0.0);
}

TEST(Mvc, InvariantUnderRigidMotionAndUniformScale) {
  const Mesh cage = bumpy_sphere();
  Eigen::MatrixXd P(250, 3);
  P << test::random_points_in_ball(150, 0.6, 14), test::random_points(100, -3.0, 3.0, 15);
  const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, P);

  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()).toRotationMatrix();
  const double s = 3.7;
  const Eigen::RowVector3d shift(10.0, -4.0, 2.5);
  Mesh moved = cage;
  moved.V = (s * cage.V * R.transpose()).rowwise() + shift;
  const Eigen::MatrixXd Pm = (s * P * R.transpose()).rowwise() + shift;
  const Eigen::MatrixXd Wm = mean_value_coordinates(moved.V, moved.F, Pm);
  EXPECT_LT((W - Wm).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Mvc, ContinuousNearAFace) {
  // At 1e-7 of the diagonal from a face, inside and outside, the weights are
  // close to the face's barycentric coordinates, zero elsewhere.
  for (const Mesh& cage : {test::cube(), test::box(1, 1, 1, 2, 2, 2), bumpy_sphere()}) {
    const FacePoints fp = face_points(cage, 60, 16);
    const double offset = 1e-7 * diagonal(cage.V);
    for (const double side : {1.0, -1.0}) {
      Eigen::MatrixXd P = fp.P;
      for (Index i = 0; i < P.rows(); ++i)
        P.row(i) +=
            side * offset * face_normal(cage, fp.face[static_cast<std::size_t>(i)]).transpose();
      const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, P);
      const Eigen::MatrixXd W0 = mean_value_coordinates(cage.V, cage.F, fp.P);
      EXPECT_LT(linear_error(W, cage, P), 1e-9);
      EXPECT_LT((W - W0).cwiseAbs().maxCoeff(), 1e-4);
      // And much closer than to anything else: nearly all weight on the face.
      for (Index i = 0; i < P.rows(); ++i) {
        double on_face = 0.0;
        for (int k = 0; k < 3; ++k)
          on_face += W(i, cage.F(fp.face[static_cast<std::size_t>(i)], k));
        EXPECT_NEAR(on_face, 1.0, 1e-4);
      }
    }
  }
}

TEST(Mvc, EpsilonSnapsToTheBoundary) {
  // Within epsilon * diagonal of a vertex the weight is exactly that vertex's.
  const Mesh cube = test::cube();
  Eigen::MatrixXd P(1, 3);
  P << 1.0 - 1e-4, 1.0, 1.0;
  const Eigen::MatrixXd loose = mean_value_coordinates(cube.V, cube.F, P, {.epsilon = 1e-3});
  EXPECT_EQ(loose.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_EQ(loose.sum(), 1.0);
  const Eigen::MatrixXd strict = mean_value_coordinates(cube.V, cube.F, P);
  EXPECT_LT(strict.maxCoeff(), 1.0 - 1e-6);
}

TEST(Mvc, RejectsInvalidInput) {
  const Mesh cube = test::cube();
  const Eigen::MatrixXd P = test::random_points(4, -0.5, 0.5, 17);
  Eigen::MatrixXd bad_p = P;
  bad_p(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(mean_value_coordinates(cube.V, cube.F, bad_p), InvalidInputError);
  Eigen::MatrixXd bad_c = cube.V;
  bad_c(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(mean_value_coordinates(bad_c, cube.F, P), InvalidInputError);
  Eigen::MatrixXi bad_f = cube.F;
  bad_f(3, 2) = static_cast<int>(cube.V.rows());
  EXPECT_THROW(mean_value_coordinates(cube.V, bad_f, P), InvalidInputError);
  bad_f(3, 2) = -1;
  EXPECT_THROW(mean_value_coordinates(cube.V, bad_f, P), InvalidInputError);
  EXPECT_THROW(mean_value_coordinates(cube.V, cube.F.leftCols(2), P), InvalidInputError);
  EXPECT_THROW(mean_value_coordinates(cube.V.leftCols(2), cube.F, P), InvalidInputError);
  EXPECT_THROW(mean_value_coordinates(cube.V, cube.F, P.leftCols(2)), InvalidInputError);
  EXPECT_THROW(mean_value_coordinates(cube.V, cube.F, P, {.epsilon = -1.0}), InvalidInputError);
  // No points is not an error.
  EXPECT_EQ(mean_value_coordinates(cube.V, cube.F, Eigen::MatrixXd(0, 3)).rows(), 0);
}

TEST(Mvc, ProgressCanCancel) {
  const Mesh cage = test::icosphere(1);
  const Eigen::MatrixXd P = test::random_points_in_ball(500, 0.9, 18);
  double last = -1.0;
  bool monotone = true;
  const Eigen::MatrixXd W =
      mean_value_coordinates(cage.V, cage.F, P, {.progress = [&](std::string_view, double f) {
                               monotone = monotone && f > last;
                               last = f;
                               return true;
                             }});
  EXPECT_TRUE(monotone);
  EXPECT_EQ(last, 1.0);
  EXPECT_EQ(W, mean_value_coordinates(cage.V, cage.F, P));
  EXPECT_THROW(mean_value_coordinates(cage.V, cage.F, P,
                                      {.progress = [](std::string_view, double) { return false; }}),
               Cancelled);
}

TEST(Mvc, DeterministicWhateverTheThreadCount) {
  const Mesh cage = bumpy_sphere();
  Eigen::MatrixXd P(600, 3);
  P << test::random_points_in_ball(400, 0.6, 19), test::random_points(200, -2.0, 2.0, 20);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Eigen::MatrixXd serial = mean_value_coordinates(cage.V, cage.F, P);
  omp_set_num_threads(2);
  const Eigen::MatrixXd parallel = mean_value_coordinates(cage.V, cage.F, P);
  const Eigen::MatrixXd again = mean_value_coordinates(cage.V, cage.F, P);
  omp_set_num_threads(threads);
  EXPECT_EQ(serial, parallel);  // bit-identical
  EXPECT_EQ(parallel, again);
}

TEST(Mvc, APointsWeightsDoNotDependOnTheOtherPoints) {
  // Points are evaluated several at a time, those at a boundary case alone:
  // a point's row is the same bits whatever its neighbours in P, on the
  // boundary, near it or far from it.
  const Mesh cage = bumpy_sphere();
  const FacePoints on_faces = face_points(cage, 6, 23);
  Eigen::MatrixXd P(23, 3);
  P << test::random_points_in_ball(10, 0.6, 21), on_faces.P, cage.V.topRows(3),
      0.5 * (cage.V.row(cage.F(0, 0)) + cage.V.row(cage.F(0, 1))), test::random_points(3, -2.0, 2.0, 22);
  const Eigen::MatrixXd W = mean_value_coordinates(cage.V, cage.F, P);
  ASSERT_TRUE(W.allFinite());
  // in reverse order, each point meets other batch neighbours
  const Eigen::MatrixXd reversed = mean_value_coordinates(cage.V, cage.F, P.colwise().reverse());
  for (Index i = 0; i < P.rows(); ++i) {
    const Eigen::MatrixXd alone = mean_value_coordinates(cage.V, cage.F, P.row(i));
    EXPECT_EQ(Eigen::MatrixXd(W.row(i)), alone) << "point " << i;
    EXPECT_EQ(Eigen::MatrixXd(W.row(i)), Eigen::MatrixXd(reversed.row(P.rows() - 1 - i))) << "point " << i;
  }
  // The boundary points still interpolate: a cage vertex gets its unit weight.
  for (Index k = 0; k < 3; ++k) EXPECT_NEAR(W(16 + k, k), 1.0, 1e-12);
}

}  // namespace
}  // namespace cager
