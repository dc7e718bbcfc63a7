#include <cager/errors.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/measures/measures.hpp>
#include <cager/mesh.hpp>
#include <cager/selection/maxvol.hpp>

#include "support/shapes.hpp"

#include <Eigen/LU>
#include <gtest/gtest.h>

#include <Eigen/QR>

#include <cmath>

namespace {

using cager::Index;

// Identity "coordinates": points are the cage vertices, so W = I and every
// measure can be predicted by hand.
struct Fixture {
  cager::Mesh cage = cager::test::cube();
  Eigen::MatrixXd W = Eigen::MatrixXd::Identity(8, 8);
  Index T = 5;
  Eigen::MatrixXd frames(const std::function<Eigen::MatrixXd(Index)>& f) const {
    Eigen::MatrixXd X(8, 3 * T);
    for (Index t = 0; t < T; ++t) X.middleCols(3 * t, 3) = f(t);
    return X;
  }
};

TEST(Measures, PerfectReconstructionHasZeroError) {
  Fixture fx;
  const Eigen::MatrixXd X = fx.frames([&](Index t) { return Eigen::MatrixXd(fx.cage.V * (1.0 + 0.1 * t)); });
  const auto m = cager::measure_sequence(fx.W, X, X, fx.cage.V, fx.cage.F, fx.cage.V);
  EXPECT_DOUBLE_EQ(m.l2_max, 0.0);
  EXPECT_DOUBLE_EQ(m.linf_max, 0.0);
  EXPECT_DOUBLE_EQ(m.diagonal, std::sqrt(12.0));
}

TEST(Measures, ConstantOffsetGivesKnownErrors) {
  Fixture fx;
  const Eigen::MatrixXd X = fx.frames([&](Index) { return fx.cage.V; });
  Eigen::MatrixXd C = X;
  C.col(0).array() += 0.3;  // frame 0, x, every point
  const auto m = cager::measure_sequence(fx.W, C, X, fx.cage.V, fx.cage.F, fx.cage.V);
  const double diag = std::sqrt(12.0);
  EXPECT_NEAR(m.l2(0), 0.3 / diag, 1e-15);
  EXPECT_NEAR(m.linf(0), 0.3 / diag, 1e-15);
  EXPECT_DOUBLE_EQ(m.l2(1), 0.0);
  EXPECT_NEAR(m.l2_mean, 0.3 / diag / 5.0, 1e-15);
  EXPECT_NEAR(m.linf_max, 0.3 / diag, 1e-15);
}

TEST(Measures, TheWorstErrorIsLocatedByPointAndFrame) {
  Fixture fx;
  const Eigen::MatrixXd X = fx.frames([&](Index) { return fx.cage.V; });
  Eigen::MatrixXd C = X;
  C(2, 3 * 1 + 1) += 0.2;  // frame 1: point 2 off by 0.2
  C(6, 3 * 3 + 2) -= 0.5;  // frame 3: point 6 off by 0.5, the largest
  C(4, 3 * 4 + 0) += 0.5;  // frame 4: point 4 off by as much, later
  C(5, 3 * 4 + 0) += 0.1;
  const auto m = cager::measure_sequence(fx.W, C, X, fx.cage.V, fx.cage.F, fx.cage.V);
  EXPECT_EQ(m.worst_frame, 3);  // the first frame of the largest error
  EXPECT_EQ(m.worst_point, 6);
  EXPECT_NEAR(m.linf_max, 0.5 / std::sqrt(12.0), 1e-15);
  ASSERT_EQ(m.linf_point.size(), fx.T);
  EXPECT_EQ(m.linf_point(1), 2);
  EXPECT_EQ(m.linf_point(3), 6);
  EXPECT_EQ(m.linf_point(4), 4);
  EXPECT_EQ(m.linf_point(0), 0);  // no error: the first point
  // Chunks give the same answer.
  cager::SequenceMeasuresAccumulator acc(fx.W, fx.cage.V, fx.cage.F, fx.cage.V, fx.T);
  acc.add(C.leftCols(6), X.leftCols(6));
  acc.add(C.rightCols(9), X.rightCols(9));
  const auto c = acc.result();
  EXPECT_EQ(c.worst_frame, 3);
  EXPECT_EQ(c.worst_point, 6);
  EXPECT_EQ(c.linf_point, m.linf_point);
}

TEST(Measures, JitterIsZeroForUniformMotionAndKnownForAcceleration) {
  Fixture fx;
  const Eigen::RowVector3d v(0.1, 0.2, -0.1);
  const Eigen::MatrixXd X = fx.frames([&](Index t) {
    return Eigen::MatrixXd(fx.cage.V.rowwise() + static_cast<double>(t) * v);
  });
  auto m = cager::measure_sequence(fx.W, X, X, fx.cage.V, fx.cage.F, fx.cage.V);
  EXPECT_NEAR(m.jitter, 0.0, 1e-15);
  EXPECT_NEAR(m.edge_stretch_max, 0.0, 1e-12);
  EXPECT_NEAR(m.laplacian_ratio_max, 1.0, 1e-12);
  // Quadratic motion x(t) = a t^2 / 2: second difference a everywhere.
  const Eigen::MatrixXd Y = fx.frames([&](Index t) {
    return Eigen::MatrixXd(fx.cage.V.rowwise() + 0.5 * static_cast<double>(t * t) * v);
  });
  m = cager::measure_sequence(fx.W, Y, Y, fx.cage.V, fx.cage.F, fx.cage.V);
  EXPECT_NEAR(m.jitter, v.norm() / std::sqrt(12.0), 1e-14);
  EXPECT_NEAR(m.motion_jitter, m.jitter, 1e-14);
  EXPECT_NEAR(m.jitter_ratio, 1.0, 1e-12);
}

TEST(Measures, StretchAndLaplacianOfAScaledCage) {
  Fixture fx;
  fx.T = 25;  // one stretched frame in 25: 4% of the edge samples, below the 95th percentile
  const Eigen::MatrixXd X = fx.frames([&](Index) { return fx.cage.V; });
  const Eigen::MatrixXd C = fx.frames([&](Index t) { return Eigen::MatrixXd(fx.cage.V * (t == 3 ? 2.0 : 1.0)); });
  const auto m = cager::measure_sequence(fx.W, C, X, fx.cage.V, fx.cage.F, fx.cage.V);
  EXPECT_NEAR(m.edge_stretch_max, std::log(2.0), 1e-12);
  EXPECT_NEAR(m.edge_stretch_p95, 0.0, 1e-12);
  EXPECT_NEAR(m.laplacian_ratio_max, 2.0, 1e-12);
}

TEST(Measures, ConditioningOfAKnownSpectrum) {
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(6, 3);
  W(0, 0) = 10;
  W(1, 1) = 2;
  W(2, 2) = 0.5;
  W(5, 2) = 1.0;  // the selection {0, 1, 5} is better conditioned than {0, 1, 2}
  const Eigen::VectorXi rows = (Eigen::VectorXi(3) << 0, 1, 5).finished();
  const auto c = cager::conditioning(W, rows);
  EXPECT_NEAR(c.cond_W, 10.0 / std::sqrt(1.25), 1e-10);
  EXPECT_NEAR(c.cond_WtW, c.cond_W * c.cond_W, 1e-8);
  EXPECT_NEAR(c.cond_WH, 10.0, 1e-10);
  EXPECT_EQ(c.sv_W.size(), 3);
}

// The spectrum of W is taken through the selection (W = B W_H, Cholesky of
// B^T B); it must agree with the Householder path that uses no selection, also
// for an ill-conditioned W and for a poor selection.
TEST(Measures, SpectrumThroughTheSelectionMatchesHouseholder) {
  const Index n = 400, m = 30;
  const Eigen::MatrixXd U = cager::test::random_matrix(n, m, 7), V = cager::test::random_matrix(m, m, 8);
  Eigen::VectorXd s(m);
  for (Index j = 0; j < m; ++j) s(j) = std::pow(10.0, -7.0 * static_cast<double>(j) / (m - 1));
  const Eigen::MatrixXd QU = Eigen::HouseholderQR<Eigen::MatrixXd>(U).householderQ() *
                             Eigen::MatrixXd::Identity(n, m);
  const Eigen::MatrixXd QV = Eigen::HouseholderQR<Eigen::MatrixXd>(V).householderQ();
  const Eigen::MatrixXd W = QU * s.asDiagonal() * QV;
  const Eigen::VectorXd reference = cager::conditioning(W, Eigen::VectorXi()).sv_W;
  ASSERT_NEAR(reference(0) / reference(m - 1), 1e7, 1e7 * 1e-6);
  const Eigen::VectorXi good = cager::maxvol(W).rows;
  const Eigen::VectorXi poor = Eigen::VectorXi::LinSpaced(m, 0, m - 1);
  for (const Eigen::VectorXi& rows : {good, poor}) {
    const auto c = cager::conditioning(W, rows);
    ASSERT_EQ(c.sv_W.size(), m);
    EXPECT_LT(((c.sv_W - reference).array() / reference.array()).abs().maxCoeff(), 1e-7);
  }
}

// singular_values_through is the part of conditioning() a caller may take
// beforehand (the pipeline does, beside the inversion's SVD): handed over in
// KnownSelection, it gives conditioning()'s own result bit for bit, and it is
// used only where conditioning() would take that path (W_H well conditioned).
TEST(Measures, TheSpectrumThroughTheSelectionGivenBeforehandIsTheOneConditioningTakes) {
  const Index n = 300, m = 20;
  const Eigen::MatrixXd W = cager::test::random_matrix(n, m, 11);
  cager::MaxVolOptions keep;
  keep.keep_coefficients = true;
  const cager::MaxVolResult mv = cager::maxvol(W, keep);
  const Eigen::VectorXd reference = cager::conditioning(W, Eigen::VectorXi()).sv_W;
  const Eigen::VectorXd through = cager::singular_values_through(W, mv.rows, mv.coefficients);
  ASSERT_EQ(through.size(), m);
  EXPECT_LT(((through - reference).array() / reference.array()).abs().maxCoeff(), 1e-10);
  EXPECT_LT(((cager::singular_values_through(W, mv.rows, Eigen::MatrixXd()) - reference).array() /
             reference.array()).abs().maxCoeff(), 1e-10);  // B computed
  const auto computed = cager::conditioning(W, mv.rows, {.sv_WH = {}, .B = mv.coefficients, .sv_W_through = {}});
  const auto given = cager::conditioning(W, mv.rows, {.sv_WH = {}, .B = mv.coefficients, .sv_W_through = through});
  EXPECT_EQ(given.sv_W, computed.sv_W);
  EXPECT_EQ(given.cond_W, computed.cond_W);
  EXPECT_EQ(given.gain, computed.gain);
  // It is taken as given where W_H is well conditioned ...
  const Eigen::VectorXd marked = 2.0 * through;
  EXPECT_EQ(cager::conditioning(W, mv.rows, {.sv_WH = {}, .B = {}, .sv_W_through = marked}).sv_W, marked);
  // ... an empty one (the function's answer when B is too large) means W's own SVD ...
  EXPECT_EQ(cager::conditioning(W, mv.rows, {.sv_WH = {}, .B = {}, .sv_W_through = Eigen::VectorXd()}).sv_W,
            reference);
  // ... and a W_H of cond >= 1e12 is never gone through, given or not.
  Eigen::MatrixXd near_singular = W;
  near_singular.row(mv.rows(1)) = W.row(mv.rows(0)) + 1e-14 * W.row(mv.rows(1));
  const auto poor = cager::conditioning(near_singular, mv.rows, {.sv_WH = {}, .B = {}, .sv_W_through = marked});
  ASSERT_GE(poor.cond_WH, 1e12);
  EXPECT_EQ(poor.sv_W, cager::conditioning(near_singular, Eigen::VectorXi()).sv_W);
  // Bad input: not a square selection, a row out of range, B of another shape.
  EXPECT_THROW(cager::singular_values_through(W, mv.rows.head(m - 1), Eigen::MatrixXd()), cager::InvalidInputError);
  Eigen::VectorXi out = mv.rows;
  out(3) = static_cast<int>(n);
  EXPECT_THROW(cager::singular_values_through(W, out, Eigen::MatrixXd()), cager::InvalidInputError);
  EXPECT_THROW(cager::singular_values_through(W, mv.rows, mv.coefficients.topRows(n - 1)), cager::InvalidInputError);
  EXPECT_THROW(cager::singular_values_through(W.topRows(m), mv.rows.head(m), Eigen::MatrixXd()),
               cager::InvalidInputError);  // not taller than wide
  const Eigen::VectorXi rect = Eigen::VectorXi::LinSpaced(m + 5, 0, m + 4);
  EXPECT_THROW(cager::conditioning(W, rect, {.sv_WH = {}, .B = {}, .sv_W_through = through}),
               cager::InvalidInputError);
}

TEST(Measures, GainsOfAKnownSpectrum) {
  // sv(W) = {10, 2, sqrt(1.25)}, sv(W_H) = {10, 2, 1}: every gain by hand.
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(6, 3);
  W(0, 0) = 10;
  W(1, 1) = 2;
  W(2, 2) = 0.5;
  W(5, 2) = 1.0;
  const auto c = cager::conditioning(W, (Eigen::VectorXi(3) << 0, 1, 5).finished());
  ASSERT_EQ(c.gain.size(), 3);
  ASSERT_EQ(c.gain_normal.size(), 3);
  EXPECT_NEAR(c.cond_gain, 1.0 / std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(c.cond_gain_normal, 8.0, 1e-10);  // (100 / 1.25) / 10
  EXPECT_NEAR(c.gain(0), 1.0, 1e-15);
  EXPECT_NEAR(c.gain(1), 1.0, 1e-14);
  EXPECT_NEAR(c.gain(2), c.cond_gain, 1e-12);
  EXPECT_NEAR(c.gain_normal(1), 5.0, 1e-12);  // 0.2 / 0.2^2
  EXPECT_NEAR(c.gain_normal(2), c.cond_gain_normal, 1e-10);
  // No selection: W alone.
  const auto alone = cager::conditioning(W, Eigen::VectorXi());
  EXPECT_EQ(alone.gain.size(), 0);
  EXPECT_EQ(alone.cond_gain, 0.0);
  EXPECT_THROW(cager::conditioning(W, (Eigen::VectorXi(3) << 0, 1, 6).finished()), cager::InvalidInputError);
}

TEST(Measures, MaxVolSpectraObeyInterlacingAndTheVolumeBound) {
  // For rows I with B = W W_H^{-1}: W_H^{-1} = W^+ B, so
  // s_m(W_H) >= s_m(W) / ||B||_2, and s_k(W_H) <= s_k(W) (rows removed);
  // MaxVol's |B_ij| <= 1 + delta bounds ||B||_2 <= sqrt(m + (n - m) m (1 + delta)^2),
  // so cond(W) / cond(W_H) >= 1 / that. Checked on badly scaled random W.
  for (unsigned seed : {1u, 2u, 3u}) {
    const Index n = 300, m = 15;
    Eigen::MatrixXd W = cager::test::random_points(n, -1.0, 1.0, seed).leftCols(3);
    W.conservativeResize(n, m);
    W.rightCols(m - 3) = Eigen::MatrixXd::NullaryExpr(n, m - 3, [&](Index i, Index j) {
      return std::sin(1.3 * static_cast<double>(i * (j + 2) + seed)) * std::pow(0.5, static_cast<double>(j));
    });
    const cager::MaxVolResult mv = cager::maxvol(W);
    ASSERT_TRUE(mv.converged);
    const auto c = cager::conditioning(W, mv.rows);
    ASSERT_EQ(c.sv_WH.size(), m);
    for (Index k = 0; k < m; ++k) EXPECT_LE(c.sv_WH(k), c.sv_W(k) * (1 + 1e-12)) << "k = " << k;
    Eigen::MatrixXd WH(m, m);
    for (Index i = 0; i < m; ++i) WH.row(i) = W.row(mv.rows(i));
    const Eigen::MatrixXd B = WH.transpose().partialPivLu().solve(W.transpose()).transpose();
    const double B2 = cager::singular_values(B)(0);
    EXPECT_GE(c.sv_WH(m - 1), c.sv_W(m - 1) / B2 * (1 - 1e-10));
    const double delta = cager::MaxVolOptions{}.delta;
    EXPECT_LE(B2, std::sqrt(m + (n - m) * m * (1 + delta) * (1 + delta)));
    EXPECT_GE(c.cond_gain, 1.0 / std::sqrt(m + (n - m) * m * (1 + delta) * (1 + delta)));
    EXPECT_NEAR(c.gain(m - 1), c.cond_gain, 1e-9 * c.cond_gain);
    EXPECT_NEAR(c.cond_gain_normal, c.cond_gain * c.cond_W, 1e-9 * c.cond_gain_normal);
  }
}

TEST(Measures, RejectsInconsistentShapes) {
  Fixture fx;
  const Eigen::MatrixXd X = fx.frames([&](Index) { return fx.cage.V; });
  EXPECT_THROW(cager::measure_sequence(fx.W, X.leftCols(6), X, fx.cage.V, fx.cage.F, fx.cage.V),
               cager::InvalidInputError);
}

}  // namespace
