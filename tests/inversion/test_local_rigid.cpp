#include <cager/errors.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/inversion/local_rigid.hpp>
#include <cager/inversion/terms.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

using cager::Index;

// A rigid motion of the whole shape, frame by frame (rows as points).
Eigen::MatrixXd rigidly_moved(const Eigen::MatrixXd& P, Index T) {
  Eigen::MatrixXd X(P.rows(), 3 * T);
  for (Index t = 0; t < T; ++t) {
    const double a = static_cast<double>(t) / static_cast<double>(T - 1);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(2.0 * a, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
    X.middleCols(3 * t, 3) = (P * R.transpose()).rowwise() + Eigen::RowVector3d(0.3, -0.5, 1.1) * a;
  }
  return X;
}

struct Bar {
  cager::Mesh cage = cager::test::box(0.45, 0.45, 1.8, 2, 2, 8);
  Eigen::MatrixXd P_R = cager::test::random_points(1200, -0.35, 0.35, 5);
  Bar() { P_R.col(2) *= 1.6 / 0.35; }
};

TEST(LocalRigid, RecoversAWholeShapeRigidMotionExactly) {
  const Bar b;
  const Index T = 5;
  const Eigen::MatrixXd X = rigidly_moved(b.P_R, T);
  const cager::LocalRigidMotions m = cager::local_rigid_motions(b.cage.V, b.P_R, X, {.neighbours = 16});
  const Eigen::MatrixXd moved = rigidly_moved(b.cage.V, T);
  EXPECT_LT((m.positions - moved).cwiseAbs().maxCoeff(), 1e-12);
  const Index nv = b.cage.V.rows();
  for (Index t = 0; t < T; ++t) {
    const double a = static_cast<double>(t) / static_cast<double>(T - 1);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(2.0 * a, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
    for (Index i = 0; i < nv; ++i)
      EXPECT_LT((m.rotations[static_cast<std::size_t>(t * nv + i)] - R).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_EQ(m.neighbourhoods.cols(), 16);
}

TEST(LocalRigid, RejectsBadInputs) {
  const Bar b;
  EXPECT_THROW(cager::local_rigid_motions(b.cage.V, b.P_R, b.P_R.topRows(10)), cager::InvalidInputError);
  EXPECT_THROW(cager::local_rigid_motions(b.cage.V, b.P_R, b.P_R, {.neighbours = 2}), cager::InvalidInputError);
  EXPECT_THROW(cager::make_term(cager::TermKind::rotated, b.cage.V, b.cage.F, b.cage.V.rows()),
               cager::InvalidInputError);
}

TEST(LocalRigid, AFrameDependentMapTakesItsOwnFramesOnly) {
  const Bar b;
  const Eigen::MatrixXd X = rigidly_moved(b.P_R, 4);
  const cager::RegularizationTerm term =
      cager::make_sequence_term(cager::TermKind::rotated, b.cage.V, b.cage.F, b.cage.V.rows(), b.P_R, X);
  ASSERT_EQ(term.frame_targets.cols(), 12);
  const Eigen::MatrixXd W = cager::compute_coordinates(b.cage.V, b.cage.F, b.P_R);
  const cager::LinearInverse inv =
      cager::precompute_inverse(W, term, {.regularization = cager::Regularization::global});
  EXPECT_EQ(inv.frame_offsets.cols(), 12);
  const Eigen::MatrixXd whole = cager::apply_inverse(inv, X);
  // A chunk of its frames, named by its first frame, gets those frames' offsets.
  const Eigen::MatrixXd chunk = cager::apply_inverse(inv, X.middleCols(6, 6), Eigen::MatrixXd(), 2);
  EXPECT_EQ(chunk, whole.rightCols(6));
  EXPECT_NE(cager::apply_inverse(inv, X.middleCols(6, 6)), whole.rightCols(6));  // as frames 0 and 1
  // Frames the map was not built for are refused.
  EXPECT_THROW(cager::apply_inverse(inv, X.leftCols(6), Eigen::MatrixXd(), 3), cager::InvalidInputError);
  EXPECT_THROW(cager::apply_inverse(inv, X.leftCols(6), Eigen::MatrixXd(), -1), cager::InvalidInputError);
  EXPECT_THROW(cager::apply_inverse(inv, Eigen::MatrixXd(X.rows(), 15)), cager::InvalidInputError);
}

TEST(LocalRigid, FramesReadByChunksGiveTheSameMotions) {
  const Bar b;
  const Eigen::MatrixXd X = rigidly_moved(b.P_R, 9);
  const cager::LocalRigidMotions whole = cager::local_rigid_motions(b.cage.V, b.P_R, X);
  cager::Sequence seq;
  seq.X = X;
  for (Index chunk : {Index{0}, Index{1}, Index{4}}) {
    auto source = cager::sequence_frame_source(seq);
    const cager::LocalRigidMotions streamed = cager::local_rigid_motions(b.cage.V, b.P_R, *source, chunk);
    EXPECT_EQ(streamed.positions, whole.positions);
    EXPECT_EQ(streamed.neighbourhoods, whole.neighbourhoods);
    ASSERT_EQ(streamed.rotations.size(), whole.rotations.size());
    for (std::size_t i = 0; i < whole.rotations.size(); ++i) EXPECT_EQ(streamed.rotations[i], whole.rotations[i]);
  }
}

// Zero cost for a rigid motion: the rigidly moved cage fits the points
// exactly (linear precision) and meets the rotated and rigid targets
// exactly, so every solver and regularization returns it. The Laplacian
// (d = 0) does not: it shrinks the regularized directions.
TEST(RotatedTerm, ARigidMotionOfTheWholeShapeIsReproducedExactly) {
  const Bar b;
  const Index T = 5;
  cager::Sequence seq;
  seq.X = rigidly_moved(b.P_R, T);
  const Eigen::MatrixXd moved = rigidly_moved(b.cage.V, T);
  for (cager::TermKind kind : {cager::TermKind::rotated, cager::TermKind::rigid})
    for (cager::Solver solver : {cager::Solver::maxvol, cager::Solver::lsq})
      for (cager::Regularization reg : {cager::Regularization::spectral, cager::Regularization::global}) {
        cager::EncodeOptions o;
        o.solver = solver;
        o.term = kind;
        o.inversion.regularization = reg;
        o.inversion.mu = 1.0;
        const cager::EncodeResult r = cager::encode(seq, b.cage.V, b.cage.F, o);
        EXPECT_LT((r.cages - moved).cwiseAbs().maxCoeff(), 1e-8)
            << cager::to_string(kind) << " " << cager::to_string(solver) << " " << cager::to_string(reg);
        EXPECT_TRUE(r.validity.valid());
      }
  cager::EncodeOptions o;
  o.term = cager::TermKind::laplacian;
  const cager::EncodeResult r = cager::encode(seq, b.cage.V, b.cage.F, o);
  EXPECT_GT((r.cages - moved).cwiseAbs().maxCoeff(), 1e-3);
}

}  // namespace

namespace {

// A knee: the upper half of the bar (z > 0.3) turns rigidly by up to
// `angle` about the x axis, the lower half (z < -0.3) stays, the angle
// blends smoothly between.
Eigen::MatrixXd knee(const Eigen::MatrixXd& P, Index T, double angle) {
  Eigen::MatrixXd X(P.rows(), 3 * T);
  for (Index t = 0; t < T; ++t) {
    const double a = static_cast<double>(t) / static_cast<double>(T - 1);
    for (Index i = 0; i < P.rows(); ++i) {
      const double u = std::clamp((P(i, 2) + 0.3) / 0.6, 0.0, 1.0);
      const double phi = a * angle * u * u * (3.0 - 2.0 * u);
      X.block(i, 3 * t, 1, 3) = P.row(i) * Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitX()).toRotationMatrix().transpose();
    }
  }
  return X;
}

}  // namespace

namespace {

Index folds(const cager::ValidityResult& v) { return v.self_intersections.sum() + v.folded.sum(); }

// The rotated term at the weights docs/benchmarks.md recommends
// (global, mu = 0.3 with MaxVol's m rows, 1 with least squares' #P).
cager::EncodeOptions rotated_options(cager::Solver solver) {
  cager::EncodeOptions o;
  o.solver = solver;
  o.term = cager::TermKind::rotated;
  o.inversion.regularization = cager::Regularization::global;
  o.inversion.mu = solver == cager::Solver::lsq ? 1.0 : 0.3;
  return o;
}

// A bar bent 57 degrees at its middle: with the Laplacian regularization
// (the paper's default) some frames' cages intersect themselves or leave
// points out; with the rotated differential coordinates every frame is
// valid, for at most 25% more mean L2 error.
// The bar bent by `angle` (radians) encoded with the default Laplacian term
// and with the rotated one, by `solver`.
struct BentBarEncodes {
  cager::EncodeResult lap, rot;
};
BentBarEncodes encode_bent_bar(double angle, cager::Solver solver) {
  const Bar b;
  cager::Sequence seq;
  seq.X = knee(b.P_R, 6, angle);
  cager::EncodeOptions base;
  base.solver = solver;
  return {cager::encode(seq, b.cage.V, b.cage.F, base),
          cager::encode(seq, b.cage.V, b.cage.F, rotated_options(solver))};
}

TEST(RotatedTerm, ABentBarStaysValidWhereTheLaplacianFolds) {
  for (cager::Solver solver : {cager::Solver::maxvol, cager::Solver::lsq}) {
    const auto [lap, rot] = encode_bent_bar(1.0, solver);
    const std::string what = cager::to_string(solver);
    ASSERT_GT(lap.validity.frames_invalid, 0) << what;  // the premise: the default fails somewhere
    EXPECT_EQ(rot.validity.frames_invalid, 0) << what;
    EXPECT_LT(rot.measures.l2_mean, 1.25 * lap.measures.l2_mean) << what;
  }
}

// Bent 86 degrees: neither is valid everywhere, but the rotated term at
// least halves the self-intersecting face pairs and the points in folds.
TEST(RotatedTerm, ABentBarFoldsLessThanWithTheLaplacian) {
  for (cager::Solver solver : {cager::Solver::maxvol, cager::Solver::lsq}) {
    const auto [lap, rot] = encode_bent_bar(1.5, solver);
    const std::string what = cager::to_string(solver);
    ASSERT_GT(folds(lap.validity), 0) << what;
    EXPECT_LE(2 * folds(rot.validity), folds(lap.validity)) << what;
    EXPECT_LT(rot.measures.l2_mean, 1.5 * lap.measures.l2_mean) << what;
  }
}

}  // namespace
