#include <cager/errors.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/inversion/terms.hpp>

#include "support/shapes.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <gtest/gtest.h>

#include <random>

namespace {

using cager::Index;

using cager::test::random_matrix;

// An ill-conditioned fitting matrix over a real cage's vertices: singular
// values spread over `decades` decades, like W_H of a large cage.
struct Problem {
  cager::Mesh cage = cager::test::icosphere(1);  // 42 vertices
  Eigen::MatrixXd A;
  cager::RegularizationTerm term;
  Problem(Index k, unsigned seed, double decades = 8.0) {
    const Index m = cage.V.rows();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(random_matrix(k, m, seed), Eigen::ComputeThinU | Eigen::ComputeThinV);
    Eigen::VectorXd s(m);
    for (Index i = 0; i < m; ++i) s(i) = std::pow(10.0, -decades * static_cast<double>(i) / (m - 1));
    A = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
    term = cager::make_term(cager::TermKind::laplacian, cage.V, cage.F, m);
  }
};

TEST(Inversion, PlainPseudoInverseRecoversExactly) {
  const Eigen::MatrixXd A = random_matrix(60, 12, 1);
  const Eigen::MatrixXd C = random_matrix(12, 3 * 5, 2);
  const cager::LinearInverse inv = cager::precompute_inverse(A, {}, {});
  EXPECT_LT((cager::apply_inverse(inv, A * C) - C).cwiseAbs().maxCoeff(), 1e-10);
  const Eigen::MatrixXd Asq = random_matrix(12, 12, 3);
  EXPECT_LT((cager::apply_inverse(cager::precompute_inverse(Asq, {}, {}), Asq * C) - C).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Inversion, ZeroSpectrumOrZeroLambdaIsExactlyThePlainSolution) {
  Problem p(80, 4);
  const cager::LinearInverse plain = cager::precompute_inverse(p.A, {}, {});
  cager::InversionOptions o{.regularization = cager::Regularization::spectral, .spectrum = 0};
  EXPECT_EQ(cager::precompute_inverse(p.A, p.term, o).M, plain.M);
  o.spectrum = 20;
  o.lambda = 0.0;
  EXPECT_EQ(cager::precompute_inverse(p.A, p.term, o).M, plain.M);
}

TEST(Inversion, LowSpectrumIsUntouched) {
  // 3 decades: the reference SVD below must resolve the singular vectors
  // (their error grows as eps / gap) for the comparison to mean anything.
  Problem p(80, 5, 3.0);
  const Eigen::MatrixXd B = random_matrix(80, 3 * 4, 6);
  const Index m = p.A.cols(), s = 10;
  const Eigen::MatrixXd plain = cager::apply_inverse(cager::precompute_inverse(p.A, {}, {}), B);
  for (double lambda : {1.0, 0.5}) {
    const cager::InversionOptions o{.regularization = cager::Regularization::spectral,
                                    .spectrum = s, .lambda = lambda};
    const Eigen::MatrixXd reg = cager::apply_inverse(cager::precompute_inverse(p.A, p.term, o), B);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(p.A, Eigen::ComputeThinV);
    const Eigen::MatrixXd VL = svd.matrixV().leftCols(m - s);
    EXPECT_LT((VL.transpose() * (reg - plain)).cwiseAbs().maxCoeff(), 1e-10 * plain.cwiseAbs().maxCoeff());
    // ... while the high part did change.
    EXPECT_GT((svd.matrixV().rightCols(s).transpose() * (reg - plain)).norm(), 1e-3);
  }
}

TEST(Inversion, HighSpectrumMatchesDirectDenseSolve) {
  Problem p(70, 7, 4.0);
  const Index m = p.A.cols(), s = 12, l = m - s;
  const Eigen::MatrixXd b = random_matrix(70, 3, 8);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(p.A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::MatrixXd V = svd.matrixV(), U = svd.matrixU();
  const Eigen::VectorXd sv = svd.singularValues();
  const Eigen::MatrixXd gL = sv.head(l).cwiseInverse().asDiagonal() * U.leftCols(l).transpose() * b;
  const Eigen::MatrixXd D = Eigen::MatrixXd(p.term.D);
  for (double lambda : {1.0, 0.3}) {
    // Stacked least squares of the same energy, solved by a dense QR.
    const Index r = D.rows();
    Eigen::MatrixXd M(r + s, s), rhs(r + s, 3);
    M.topRows(r) = std::sqrt(lambda) * D * V.rightCols(s);
    M.bottomRows(s) = std::sqrt(1.0 - lambda) * Eigen::MatrixXd(sv.tail(s).asDiagonal());
    rhs.topRows(r) = -std::sqrt(lambda) * D * V.leftCols(l) * gL;
    rhs.bottomRows(s) = std::sqrt(1.0 - lambda) * U.rightCols(s).transpose() * b;
    const Eigen::MatrixXd gK = M.colPivHouseholderQr().solve(rhs);
    const Eigen::MatrixXd expected = V.leftCols(l) * gL + V.rightCols(s) * gK;
    const cager::InversionOptions o{.regularization = cager::Regularization::spectral,
                                    .spectrum = s, .lambda = lambda};
    const Eigen::MatrixXd got = cager::apply_inverse(cager::precompute_inverse(p.A, p.term, o), b);
    EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-8 * expected.cwiseAbs().maxCoeff()) << lambda;
    if (lambda == 1.0) {
      // The high part minimises the Laplacian energy: perturbing it only raises it.
      const double e0 = (D * got).squaredNorm();
      for (Index k = 0; k < s; ++k) {
        const Eigen::MatrixXd bumped = got + 1e-3 * V.col(l + k) * Eigen::RowVector3d(1, -1, 0.5);
        EXPECT_GE((D * bumped).squaredNorm(), e0 * (1.0 - 1e-12));
      }
    }
  }
}

TEST(Inversion, AdaptiveThresholdCountsSmallSingularValues) {
  Problem p(80, 9);
  const Index m = p.A.cols();
  const cager::InversionOptions o{.regularization = cager::Regularization::spectral,
                                  .spectrum_tau = 1e-4};
  const cager::LinearInverse inv = cager::precompute_inverse(p.A, p.term, o);
  Index expected = 0;
  for (Index i = 0; i < m; ++i) expected += inv.singular_values(i) < 1e-4 * inv.singular_values(0);
  EXPECT_EQ(inv.regularized_directions, expected);
  EXPECT_GT(expected, 10);
  EXPECT_LT(expected, m);
}

TEST(Inversion, GlobalTendsToPlainAsMuVanishes) {
  const Eigen::MatrixXd A = random_matrix(90, 42, 10);
  const cager::Mesh cage = cager::test::icosphere(1);
  const auto term = cager::make_term(cager::TermKind::laplacian, cage.V, cage.F, 42);
  const Eigen::MatrixXd b = random_matrix(90, 3, 11);
  const Eigen::MatrixXd plain = cager::apply_inverse(cager::precompute_inverse(A, {}, {}), b);
  double previous = 1e300;
  for (double mu : {1e-1, 1e-3, 1e-5, 1e-8}) {
    const cager::InversionOptions o{.regularization = cager::Regularization::global, .mu = mu};
    const double diff = (cager::apply_inverse(cager::precompute_inverse(A, term, o), b) - plain).norm();
    EXPECT_LT(diff, previous);
    previous = diff;
  }
  EXPECT_LT(previous, 1e-6 * plain.norm());
}

TEST(Inversion, GlobalMatchesNormalEquations) {
  const Eigen::MatrixXd A = random_matrix(90, 42, 12);
  const cager::Mesh cage = cager::test::icosphere(1);
  auto term = cager::make_term(cager::TermKind::reference, cage.V, cage.F, 42);
  const Eigen::MatrixXd b = random_matrix(90, 3, 13);
  const double mu = 0.7;
  const Eigen::MatrixXd D(term.D);
  const Eigen::MatrixXd N = A.transpose() * A + mu * D.transpose() * D;
  const Eigen::MatrixXd expected = N.ldlt().solve(A.transpose() * b + mu * D.transpose() * term.d);
  const cager::InversionOptions o{.regularization = cager::Regularization::global, .mu = mu};
  const Eigen::MatrixXd got = cager::apply_inverse(cager::precompute_inverse(A, term, o), b);
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Inversion, ConsistentDataAndReferenceTermGiveTheReference) {
  // When the data is the reference pose itself, "closeness to the reference"
  // and the data agree: the spectral solution is the reference for any lambda.
  Problem p(60, 14);
  p.term = cager::make_term(cager::TermKind::reference, p.cage.V, p.cage.F, p.cage.V.rows());
  const Eigen::MatrixXd b = p.A * p.cage.V;
  for (double lambda : {1.0, 0.5}) {
    const cager::InversionOptions o{.regularization = cager::Regularization::spectral,
                                    .spectrum = 15, .lambda = lambda};
    const Eigen::MatrixXd got = cager::apply_inverse(cager::precompute_inverse(p.A, p.term, o), b);
    EXPECT_LT((got - p.cage.V).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(Inversion, TemporalTermChainsFrames) {
  Problem p(60, 15);
  const Index m = p.A.cols(), s = 10;
  auto term = cager::make_term(cager::TermKind::previous, p.cage.V, p.cage.F, m);
  ASSERT_TRUE(term.temporal);
  const cager::InversionOptions o{.regularization = cager::Regularization::spectral, .spectrum = s};
  const cager::LinearInverse inv = cager::precompute_inverse(p.A, term, o);
  const Eigen::MatrixXd B = random_matrix(60, 3 * 4, 16);
  const Eigen::MatrixXd C = cager::apply_inverse(inv, B, p.cage.V);
  // Frame by frame with an explicit target d = C_{t-1} must agree.
  Eigen::MatrixXd prev = p.cage.V;
  for (Index t = 0; t < 4; ++t) {
    auto ref = cager::make_term(cager::TermKind::reference, prev, p.cage.F, m);
    const Eigen::MatrixXd ct = cager::apply_inverse(cager::precompute_inverse(p.A, ref, o), B.middleCols(3 * t, 3));
    EXPECT_LT((ct - C.middleCols(3 * t, 3)).cwiseAbs().maxCoeff(), 1e-8);
    prev = ct;
  }
}

TEST(Inversion, RejectsBadInput) {
  const Eigen::MatrixXd A = random_matrix(10, 12, 1);
  EXPECT_THROW(cager::precompute_inverse(A, {}, {}), cager::InvalidInputError);
  Eigen::MatrixXd singular = random_matrix(20, 4, 2);
  singular.col(3).setZero();
  EXPECT_THROW(cager::precompute_inverse(singular, {}, {}), cager::SolverError);
  Problem p(50, 3);
  cager::InversionOptions o{.regularization = cager::Regularization::spectral, .lambda = 1.5};
  EXPECT_THROW(cager::precompute_inverse(p.A, p.term, o), cager::InvalidInputError);
  const cager::LinearInverse inv = cager::precompute_inverse(p.A, {}, {});
  EXPECT_THROW(cager::apply_inverse(inv, random_matrix(49, 3, 1)), cager::InvalidInputError);
}

TEST(Terms, LaplaciansHaveZeroRowSumsAndKillConstants) {
  const cager::Mesh cage = cager::test::icosphere(2);
  for (const auto& L : {cager::uniform_laplacian(cage.V.rows(), cage.F),
                        cager::cotangent_laplacian(cage.V, cage.F)}) {
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(cage.V.rows());
    EXPECT_LT((L * ones).cwiseAbs().maxCoeff(), 1e-12);
    for (Index i = 0; i < L.rows(); ++i) EXPECT_DOUBLE_EQ(L.coeff(i, i), 1.0);
  }
  // The differential term's target reproduces the reference exactly.
  const auto t = cager::make_term(cager::TermKind::differential, cage.V, cage.F, cage.V.rows() + 5);
  EXPECT_EQ(t.D.cols(), cage.V.rows() + 5);
  EXPECT_LT((t.D.leftCols(cage.V.rows()) * cage.V - t.d).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_THROW(cager::parse_term_kind("smooth"), cager::InvalidInputError);
}

}  // namespace

namespace {

TEST(Inversion, SpectralCountLeavesAsManyDirectionsFittedAsRegularized) {
  EXPECT_EQ(cager::spectral_directions(20, 351), 20);
  EXPECT_EQ(cager::spectral_directions(20, 40), 20);
  EXPECT_EQ(cager::spectral_directions(20, 30), 10);
  EXPECT_EQ(cager::spectral_directions(20, 20), 0);
  EXPECT_EQ(cager::spectral_directions(20, 8), 0);
  EXPECT_EQ(cager::spectral_directions(0, 8), 0);
  for (Index m = 1; m < 100; ++m) {
    const Index s = cager::spectral_directions(20, m);
    EXPECT_LE(s, m - s);
    EXPECT_LE(s, 20);
  }
}

TEST(Inversion, DefaultSpectralCountIsThePapersUpTo400UnknownsAndOneInTwentyBeyond) {
  EXPECT_EQ(cager::default_spectrum(0), 20);
  EXPECT_EQ(cager::default_spectrum(8), 20);
  EXPECT_EQ(cager::default_spectrum(351), 20);
  EXPECT_EQ(cager::default_spectrum(400), 20);
  EXPECT_EQ(cager::default_spectrum(401), 21);
  EXPECT_EQ(cager::default_spectrum(1000), 50);
  EXPECT_EQ(cager::default_spectrum(1994), 100);
  for (Index m = 400; m < 3000; ++m) {
    const Index s = cager::default_spectrum(m);
    EXPECT_GE(20 * s, m);
    EXPECT_LT(20 * (s - 1), m);
  }
  // Unset, the map is the one of the explicit default count; an explicit count
  // is taken as given.
  const Index m = 600;
  const Eigen::MatrixXd A = random_matrix(m + 40, m, 31);
  cager::RegularizationTerm term;
  term.D = Eigen::SparseMatrix<double>(m, m);
  term.D.setIdentity();
  cager::InversionOptions unset{.regularization = cager::Regularization::spectral};
  cager::InversionOptions thirty = unset, twenty = unset;
  thirty.spectrum = 30;
  twenty.spectrum = 20;
  const cager::LinearInverse a = cager::precompute_inverse(A, term, unset);
  const cager::LinearInverse b = cager::precompute_inverse(A, term, thirty);
  const cager::LinearInverse c = cager::precompute_inverse(A, term, twenty);
  EXPECT_EQ(a.regularized_directions, 30);
  EXPECT_EQ(c.regularized_directions, 20);
  EXPECT_EQ(a.M, b.M);
  EXPECT_NE(a.M, c.M);
  cager::InversionOptions negative = unset;
  negative.spectrum = -1;
  EXPECT_THROW(cager::precompute_inverse(A, term, negative), cager::InvalidInputError);
}

TEST(Inversion, DefaultSpectralOnASmallSystemIsThePlainFit) {
  // m = 8 (a cube cage) under the default s = 20, lambda = 1: the data decides.
  const cager::Mesh cube = cager::test::cube();
  const Eigen::MatrixXd A = random_matrix(50, 8, 21);
  const Eigen::MatrixXd C = random_matrix(8, 3 * 3, 22);
  const auto term = cager::make_term(cager::TermKind::laplacian, cube.V, cube.F, 8);
  const cager::InversionOptions o{.regularization = cager::Regularization::spectral};
  const cager::LinearInverse inv = cager::precompute_inverse(A, term, o);
  EXPECT_EQ(inv.regularized_directions, 0);
  EXPECT_LT((cager::apply_inverse(inv, A * C) - C).cwiseAbs().maxCoeff(), 1e-10);
}

}  // namespace
