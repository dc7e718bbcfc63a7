#include <cager/demo.hpp>
#include <cager/errors.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/inversion/lawson.hpp>
#include <cager/inversion/terms.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace {

using cager::Index;
using cager::test::random_matrix;

// Largest point error max_{i,t} ||(A C_t - b_t)_i|| of a map, computed
// apart from the solver.
double max_point_error(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const cager::LinearInverse& inv) {
  const Eigen::MatrixXd R = A * cager::apply_inverse(inv, B) - B;
  double e = 0.0;
  for (Index i = 0; i < R.rows(); ++i)
    for (Index t = 0; t < R.cols() / 3; ++t) e = std::max(e, R.row(i).segment(3 * t, 3).norm());
  return e;
}

// Targets that no C fits: an exact fit plus noise, heavier on a few rows.
struct Noisy {
  Eigen::MatrixXd A, B;
  Noisy(Index k, Index m, Index T, unsigned seed) : Noisy(random_matrix(k, m, seed), random_matrix(m, 3 * T, seed + 1), seed) {}
  Noisy(const Eigen::MatrixXd& A_, const Eigen::MatrixXd& C, unsigned seed) : A(A_) {
    const Index k = A.rows();
    const Index T = C.cols() / 3;
    B = A * C;
    std::mt19937 rng(seed + 2);
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    for (Index i = 0; i < k; ++i)
      for (Index j = 0; j < 3 * T; ++j) B(i, j) += (i % 17 == 0 ? 5.0 : 1.0) * u(rng);
  }
};

cager::LawsonOptions unregularized(int iterations) {
  cager::LawsonOptions o;
  o.iterations = iterations;
  o.inversion.regularization = cager::Regularization::none;
  o.rms_budget = std::numeric_limits<double>::infinity();
  return o;
}

TEST(Lawson, RecoversTheGeneratingUnknownsAndStopsAtAnExactFit) {
  const Eigen::MatrixXd A = random_matrix(80, 12, 1);
  const Eigen::MatrixXd C = random_matrix(12, 3 * 4, 2);
  const cager::LawsonResult r = cager::lawson_inverse(A, A * C, {}, Eigen::MatrixXd(), unregularized(8));
  EXPECT_LT((cager::apply_inverse(r.inverse, A * C) - C).cwiseAbs().maxCoeff(), 1e-10);
  // Nothing to reweight after an exact plain fit.
  EXPECT_EQ(r.trace.max_error.size(), 1u);
  EXPECT_EQ(r.trace.best, 0);
}

TEST(Lawson, RecoversTheGeneratingCagesThroughTheEncoder) {
  // A sequence generated through the cage's own coordinates.
  const cager::Mesh cage = cager::test::box(1.0, 1.0, 1.5, 2, 2, 3);
  Eigen::MatrixXd P_R = cager::test::random_points(500, -0.9, 0.9, 21);
  P_R.col(2) *= 1.5;
  const Eigen::MatrixXd W = cager::compute_coordinates(cage.V, cage.F, P_R);
  const Eigen::MatrixXd cages = cager::test::animate_cage(cage.V, 5, "twist");
  cager::Sequence seq;
  seq.X = W * cages;
  cager::EncodeOptions o;
  o.solver = cager::Solver::lawson;
  o.inversion.regularization = cager::Regularization::none;
  const cager::EncodeResult r = cager::encode(seq, cage.V, cage.F, o);
  EXPECT_LT((r.cages - cages).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT(r.measures.linf_max, 1e-9);
}

TEST(Lawson, NoSolveIsWorseThanLeastSquaresAndTheBestIsMuchBetter) {
  const Noisy p(240, 10, 4, 3);
  const double lsq = max_point_error(p.A, p.B, cager::precompute_inverse(p.A, {}, {}));
  for (const cager::FrameNorm norm : {cager::FrameNorm::worst, cager::FrameNorm::rms}) {
    cager::LawsonOptions o = unregularized(30);
    o.frame_norm = norm;
    o.tolerance = 0.0;
    o.patience = 30;
    const cager::LawsonResult r = cager::lawson_inverse(p.A, p.B, {}, Eigen::MatrixXd(), o);
    ASSERT_EQ(r.trace.max_error.size(), 31u);
    // Solve 0 is the plain fit; the returned map is the best solve.
    EXPECT_NEAR(r.trace.max_error[0], lsq, 1e-12 * lsq);
    const double best = max_point_error(p.A, p.B, r.inverse);
    EXPECT_NEAR(best, r.trace.max_error[static_cast<std::size_t>(r.trace.best)], 1e-12 * lsq);
    EXPECT_EQ(r.trace.max_error[static_cast<std::size_t>(r.trace.best)],
              *std::min_element(r.trace.max_error.begin(), r.trace.max_error.end()));
    // The worst-frame norm aims at the largest error itself; the rms norm
    // at each point's mean over the frames, which the largest error follows
    // less closely.
    EXPECT_LT(best, (norm == cager::FrameNorm::worst ? 0.8 : 0.95) * lsq) << cager::to_string(norm);
    // ... at a cost in the mean error, which least squares minimises.
    EXPECT_GE(r.trace.rms_error[static_cast<std::size_t>(r.trace.best)], r.trace.rms_error[0]);
  }
}

TEST(Lawson, LowerBoundRisesMonotonicallyAndBoundsEveryError) {
  // Lawson's theorem (exponent 1, the rms frame norm, no regularization):
  // the weighted error rises toward the minimax error from below.
  const Noisy p(200, 8, 3, 5);
  cager::LawsonOptions o = unregularized(60);
  o.frame_norm = cager::FrameNorm::rms;
  o.tolerance = 0.0;
  o.patience = 60;
  o.weight_floor = 0.0;
  const cager::LawsonTrace t = cager::lawson_inverse(p.A, p.B, {}, Eigen::MatrixXd(), o).trace;
  ASSERT_EQ(t.lower_bound.size(), t.max_error.size());
  const double top = *std::max_element(t.lower_bound.begin(), t.lower_bound.end());
  const double best = *std::min_element(t.max_error.begin(), t.max_error.end());
  EXPECT_LE(top, best);  // a lower bound on every C's largest error
  // The bound of the per-frame weighted fits; over all frames (rms norm) it
  // rises at every solve.
  EXPECT_LT(t.lower_bound.front(), 0.9 * top);
  // The gap left after the iterations: the best solve is near the minimax fit.
  EXPECT_LT(best, 1.5 * top);
}

TEST(Lawson, RmsNormWeightedErrorIsMonotone) {
  // The quantity of Lawson's proof, sqrt(sum_i w_i r_i^2) with r_i the
  // point's residual over all frames and sum w = 1, rises at every solve.
  // It equals sqrt(T) times the rms of the frames' weighted errors; with
  // one frame it is the lower bound itself.
  const Noisy p(150, 6, 1, 7);
  cager::LawsonOptions o = unregularized(40);
  o.frame_norm = cager::FrameNorm::rms;
  o.tolerance = 0.0;
  o.patience = 40;
  o.weight_floor = 0.0;
  const cager::LawsonTrace t = cager::lawson_inverse(p.A, p.B, {}, Eigen::MatrixXd(), o).trace;
  ASSERT_EQ(t.lower_bound.size(), 41u);
  for (std::size_t k = 1; k < t.lower_bound.size(); ++k)
    EXPECT_GE(t.lower_bound[k], t.lower_bound[k - 1] * (1.0 - 1e-10)) << "solve " << k;
}

TEST(Lawson, ZeroIterationsIsExactlyTheRegularizedLeastSquares) {
  const cager::Mesh cage = cager::test::icosphere(1);
  const Index m = cage.V.rows();
  const Eigen::MatrixXd A = random_matrix(120, m, 9);
  const Eigen::MatrixXd B = random_matrix(120, 6, 10);
  const cager::RegularizationTerm term = cager::make_term(cager::TermKind::laplacian, cage.V, cage.F, m);
  cager::LawsonOptions o;
  o.iterations = 0;
  o.inversion = {.regularization = cager::Regularization::spectral, .spectrum = 10};
  const cager::LawsonResult r = cager::lawson_inverse(A, B, term, Eigen::MatrixXd(), o);
  const cager::LinearInverse plain = cager::precompute_inverse(A, term, o.inversion);
  EXPECT_EQ(r.inverse.M, plain.M);
  EXPECT_EQ(r.inverse.regularized_directions, plain.regularized_directions);
  EXPECT_TRUE(r.trace.lower_bound.empty());  // no bound for a regularized fit
}

TEST(Lawson, RegularizedIterationsLowerTheLargestError) {
  // The sub-spectral regularization acts on every weighted solve. The
  // generating cages are smooth (affine images of the cage), as a cage
  // animation is: the Laplacian term then costs the fit little.
  const cager::Mesh cage = cager::test::icosphere(1);
  const Index m = cage.V.rows();
  const Index T = 3;
  Eigen::MatrixXd C(m, 3 * T);
  for (Index t = 0; t < T; ++t)
    C.middleCols(3 * t, 3) = cage.V * (Eigen::Matrix3d::Identity() + 0.3 * random_matrix(3, 3, 20 + t));
  const Noisy p(random_matrix(300, m, 11), C, 11);
  const cager::RegularizationTerm term = cager::make_term(cager::TermKind::laplacian, cage.V, cage.F, m);
  cager::LawsonOptions o;
  o.iterations = 10;
  o.inversion = {.regularization = cager::Regularization::spectral, .spectrum = 10};
  const cager::LawsonResult r = cager::lawson_inverse(p.A, p.B, term, Eigen::MatrixXd(), o);
  EXPECT_EQ(r.inverse.regularized_directions, 10);
  const double lsq = max_point_error(p.A, p.B, cager::precompute_inverse(p.A, term, o.inversion));
  EXPECT_LT(max_point_error(p.A, p.B, r.inverse), 0.9 * lsq);
}

TEST(Lawson, RmsBudgetBoundsTheMeanErrorSpent) {
  const Noisy p(240, 10, 4, 3);
  for (const double budget : {0.0, 0.05, 0.3}) {
    cager::LawsonOptions o = unregularized(30);
    o.rms_budget = budget;
    o.tolerance = 0.0;
    o.patience = 30;
    const cager::LawsonTrace t = cager::lawson_inverse(p.A, p.B, {}, Eigen::MatrixXd(), o).trace;
    const std::size_t best = static_cast<std::size_t>(t.best);
    EXPECT_LE(t.rms_error[best], (1.0 + budget) * t.rms_error[0]) << budget;
    // The iterations stopped at the first solve over the budget.
    ASSERT_TRUE(t.over_budget) << budget;
    EXPECT_GT(t.rms_error.back(), (1.0 + budget) * t.rms_error[0]);
    for (std::size_t k = 1; k + 1 < t.rms_error.size(); ++k) {
      EXPECT_LE(t.rms_error[k], (1.0 + budget) * t.rms_error[0]);
    }
    if (budget == 0.0) {
      EXPECT_EQ(t.best, 0);
    }
    if (budget == 0.3) {
      EXPECT_LT(t.max_error[best], t.max_error[0]);
    }
  }
}

TEST(Lawson, StopsAfterPatienceSolvesWithoutProgress) {
  const Noisy p(100, 6, 2, 13);
  cager::LawsonOptions o = unregularized(20);
  o.tolerance = 0.99;  // no solve lowers the error by 99%
  o.patience = 3;
  const cager::LawsonTrace t = cager::lawson_inverse(p.A, p.B, {}, Eigen::MatrixXd(), o).trace;
  EXPECT_EQ(t.max_error.size(), 4u);  // the plain solve, then 3 without progress
  EXPECT_TRUE(t.stalled);
  o.tolerance = 0.0;
  o.patience = 100;
  o.iterations = 5;
  const cager::LawsonTrace all = cager::lawson_inverse(p.A, p.B, {}, Eigen::MatrixXd(), o).trace;
  EXPECT_EQ(all.max_error.size(), 6u);
  EXPECT_FALSE(all.stalled);
}

TEST(Lawson, RejectsBadOptionsAndShapes) {
  const Noisy p(50, 5, 1, 17);
  auto run = [&](const cager::LawsonOptions& o) { return cager::lawson_inverse(p.A, p.B, {}, Eigen::MatrixXd(), o); };
  cager::LawsonOptions o = unregularized(2);
  o.exponent = 0.0;
  EXPECT_THROW(run(o), cager::InvalidInputError);
  o = unregularized(-1);
  EXPECT_THROW(run(o), cager::InvalidInputError);
  o = unregularized(2);
  o.patience = 0;
  EXPECT_THROW(run(o), cager::InvalidInputError);
  o = unregularized(2);
  o.weight_floor = 1.0;
  EXPECT_THROW(run(o), cager::InvalidInputError);
  o = unregularized(2);
  o.rms_budget = -0.1;
  EXPECT_THROW(run(o), cager::InvalidInputError);
  EXPECT_THROW(cager::lawson_inverse(p.A, p.B.topRows(10), {}, Eigen::MatrixXd(), unregularized(2)), cager::InvalidInputError);
  EXPECT_THROW(cager::parse_frame_norm("mean"), cager::InvalidInputError);
  EXPECT_EQ(cager::parse_frame_norm(cager::to_string(cager::FrameNorm::rms)), cager::FrameNorm::rms);
}

TEST(Lawson, EncoderLowersTheDemoSceneWorstError) {
  const cager::DemoScene demo = cager::make_demo_scene();
  cager::EncodeOptions o;
  o.solver = cager::Solver::lsq;
  const cager::EncodeResult lsq = cager::encode(demo.sequence, demo.cage.V, demo.cage.F, o);
  o.solver = cager::Solver::lawson;
  const cager::EncodeResult lawson = cager::encode(demo.sequence, demo.cage.V, demo.cage.F, o);
  EXPECT_NEAR(lawson.lawson.max_error.front() / lsq.measures.diagonal, lsq.measures.linf_max,
              1e-9 * lsq.measures.linf_max);
  EXPECT_LT(lawson.measures.linf_max, lsq.measures.linf_max);
  EXPECT_EQ(cager::parse_solver("lawson"), cager::Solver::lawson);
}

}  // namespace
