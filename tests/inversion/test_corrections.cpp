#include <cager/coordinates/coordinates.hpp>
#include <cager/errors.hpp>
#include <cager/inversion/corrections.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace {

using cager::Index;

// An icosphere cage twisting and stretching over T frames, points inside it,
// and input frames in which a few points do not follow their coordinates:
// they move with other cage vertices (true corrections S_true of a few
// nonzeros, summing to zero and orthogonal to the reference cage, as the fit
// must keep them).
struct Twisted {
  cager::Mesh cage = cager::test::icosphere(1);
  Eigen::MatrixXd P = 0.7 * cager::test::icosphere(2).V;
  Eigen::MatrixXd W = cager::compute_coordinates(cage.V, cage.F, P);
  Index T = 12;
  Eigen::MatrixXd cages, X;
  std::vector<Index> moved = {3, 17, 40};
  Twisted() {
    const Index m = cage.V.rows();
    cages.resize(m, 3 * T);
    for (Index t = 0; t < T; ++t) {
      const double a = 0.15 * static_cast<double>(t), s = 1.0 + 0.03 * static_cast<double>(t);
      for (Index j = 0; j < m; ++j) {
        const Eigen::RowVector3d v = cage.V.row(j);
        const double twist = a * v(2);
        cages.block(j, 3 * t, 1, 3) << std::cos(twist) * v(0) - std::sin(twist) * v(1),
            std::sin(twist) * v(0) + std::cos(twist) * v(1), s * v(2) + 0.1 * std::sin(a) * v(0) * v(0);
      }
    }
    Eigen::MatrixXd F = W;
    for (Index i : moved) F.row(i) += true_correction(i);
    X = F * cages;
  }
  // Six unknowns, in the null space of [1, C_R] restricted to them.
  Eigen::RowVectorXd true_correction(Index i) const {
    const Index m = cage.V.rows();
    const Index J[6] = {(i * 7) % m, (i * 7 + 3) % m, (i * 7 + 5) % m, (i * 7 + 8) % m, (i * 7 + 9) % m,
                        (i * 7 + 11) % m};
    Eigen::MatrixXd E(6, 4);
    for (int k = 0; k < 6; ++k) E.row(k) << 1.0, cage.V.row(J[k]);
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(E);
    const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(6, 6);
    const Eigen::VectorXd s = 0.2 * (Q.col(4) + 0.5 * Q.col(5));
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(m);
    for (int k = 0; k < 6; ++k) row(J[k]) += s(k);
    return row;
  }
  double diagonal() const { return (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm(); }
  Eigen::VectorXd worst(const Eigen::MatrixXd& F) const {
    const Eigen::MatrixXd R = X - F * cages;
    Eigen::VectorXd w = Eigen::VectorXd::Zero(P.rows());
    for (Index t = 0; t < T; ++t) w = w.cwiseMax(R.middleCols(3 * t, 3).rowwise().norm());
    return w;
  }
};

cager::CorrectionOptions options(double linf) {
  cager::CorrectionOptions o;
  o.linf = linf;
  o.max_nonzeros = 24;
  o.goal = 0.01;
  o.ridge = 1e-12;
  o.radius = 0;  // the supports of Twisted's true corrections reach across the cage
  return o;
}

TEST(Corrections, RecoverThePointsThatDoNotFollowTheirCoordinates) {
  const Twisted s;
  const double diag = s.diagonal();
  const Eigen::VectorXd before = s.worst(s.W);
  for (Index i : s.moved) ASSERT_GT(before(i), 0.01 * diag) << "point " << i << " follows: the test would not test";
  const cager::CoordinateCorrections c =
      cager::fit_corrections(s.W, s.cages, s.X, s.cage.V, s.cage.V.rows(), diag, options(0.005));
  // Only the points above the threshold are corrected: the three moved ones.
  ASSERT_EQ(c.size(), 3);
  for (Index k = 0; k < 3; ++k) EXPECT_EQ(c.points(k), s.moved[static_cast<std::size_t>(k)]);
  Eigen::MatrixXd F = s.W;
  cager::add_corrections(c, F);
  const Eigen::VectorXd after = s.worst(F);
  for (Index i : s.moved) EXPECT_LT(after(i), 0.05 * before(i)) << "point " << i;
  EXPECT_LT(after.maxCoeff(), 0.005 * diag);
}

TEST(Corrections, KeepPartitionOfUnityAndLinearPrecisionSoAffineMapsOfTheCageMapThePoints) {
  const Twisted s;
  const double diag = s.diagonal();
  const cager::CoordinateCorrections c =
      cager::fit_corrections(s.W, s.cages, s.X, s.cage.V, s.cage.V.rows(), diag, options(0.005));
  ASSERT_GT(c.nonzeros(), 0);
  Eigen::MatrixXd F = s.W;
  cager::add_corrections(c, F);
  // The values are on the file's grid, their rows still sum to one (the
  // rounding's leftover is put back), and they reproduce the reference
  // points to within the rounding: half a step per nonzero, times the
  // cage's reach from its centroid.
  for (Index e = 0; e < c.nonzeros(); ++e) {
    const double q = static_cast<double>(c.values(e)) / cager::kCorrectionStep;
    EXPECT_EQ(q, std::round(q));
    EXPECT_NE(q, 0.0) << "a zero entry is left out (it costs bytes, and -0.0 would not round-trip its bits)";
  }
  EXPECT_LT((F.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  const double reach = (s.cage.V.rowwise() - s.cage.V.colwise().mean()).rowwise().norm().maxCoeff();
  const double rounding = 24 * 0.5 * cager::kCorrectionStep * reach;
  EXPECT_LT((F * s.cage.V - s.P).rowwise().norm().maxCoeff(), rounding + 1e-12);
  // An affine map of the cage maps the corrected points the same way.
  Eigen::Matrix3d A;
  A << 1.2, 0.3, -0.1, 0.0, 0.8, 0.4, 0.2, -0.5, 1.1;
  const Eigen::RowVector3d t(0.3, -2.0, 5.0);
  const Eigen::MatrixXd moved = (s.cage.V * A.transpose()).rowwise() + t;
  const Eigen::MatrixXd expected = ((F * s.cage.V) * A.transpose()).rowwise() + t;
  EXPECT_LT((F * moved - expected).rowwise().norm().maxCoeff(), 1e-9 * diag);
  // The corrected rows differ from W in at most max_nonzeros entries.
  for (Index k = 0; k < c.size(); ++k) EXPECT_LE(c.offsets(k + 1) - c.offsets(k), 24);
}

TEST(Corrections, KeepLinearPrecisionWhenFewFramesLeaveTheSumsNearlySingular) {
  // Two frames and noise: G = sum C_t C_t^T has rank 6 of 42, the ridge alone
  // keeps it invertible, and every point's support is fitted to noise. The
  // constraints must hold all the same (a solve through the normal equations
  // of the constraints lost them here by up to 20 times a coordinate).
  const Twisted s;
  const Index T = 2, m = s.cage.V.rows();
  const Eigen::MatrixXd cages = s.cages.leftCols(3 * T);
  Eigen::MatrixXd X = s.W * cages;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1e-2);
  for (Index j = 0; j < X.cols(); ++j)
    for (Index i = 0; i < X.rows(); ++i) X(i, j) += noise(rng);
  const double diag = s.diagonal();
  cager::CorrectionOptions o;
  o.linf = 0.002;
  const cager::CoordinateCorrections c = cager::fit_corrections(s.W, cages, X, s.cage.V, m, diag, o);
  ASSERT_GT(c.size(), s.P.rows() / 2) << "few points corrected: the test would not test";
  Eigen::MatrixXd F = s.W;
  cager::add_corrections(c, F);
  EXPECT_LT((F.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  const double reach = (s.cage.V.rowwise() - s.cage.V.colwise().mean()).rowwise().norm().maxCoeff();
  const double rounding = static_cast<double>(o.max_nonzeros) * 0.5 * cager::kCorrectionStep * reach;
  EXPECT_LT((F * s.cage.V - s.P).rowwise().norm().maxCoeff(), rounding + 1e-12);
  // And the fit lowers what it fits: the residual over both frames.
  EXPECT_LT((X - F * cages).squaredNorm(), (X - s.W * cages).squaredNorm());
}

TEST(Corrections, ARadiusKeepsEachPointsSupportNearItSoAnEditMovesItWithTheCageAround) {
  // Twisted's points do not follow their coordinates through cage vertices
  // across the sphere. With no radius the fit uses such far vertices; with
  // one, every unknown of a point's correction is within reach of it (the
  // radius, or its 12 nearest vertices when they reach farther), so a cage
  // vertex dragged elsewhere leaves the point as plain MVC would.
  const Twisted s;
  const double diag = s.diagonal();
  cager::CorrectionOptions o = options(0.005);
  o.radius = 0.2;
  // How far past its reach a point's support goes (<= 0: within it).
  const auto beyond_reach = [&](const cager::CoordinateCorrections& c) {
    double worst = -1;
    for (Index k = 0; k < c.size(); ++k) {
      const Eigen::VectorXd d = (s.cage.V.rowwise() - s.P.row(c.points(k))).rowwise().norm() / diag;
      std::vector<double> sorted(d.data(), d.data() + d.size());
      std::sort(sorted.begin(), sorted.end());
      const double reach = std::max(o.radius, sorted[11]);
      for (Index e = c.offsets(k); e < c.offsets(k + 1); ++e) worst = std::max(worst, d(c.columns(e)) - reach);
    }
    return worst;
  };
  o.radius = 0;
  const cager::CoordinateCorrections anywhere =
      cager::fit_corrections(s.W, s.cages, s.X, s.cage.V, s.cage.V.rows(), diag, o);
  o.radius = 0.2;
  ASSERT_GT(beyond_reach(anywhere), 0.05) << "the supports are all near: the test would not test";
  const cager::CoordinateCorrections near = cager::fit_corrections(s.W, s.cages, s.X, s.cage.V, s.cage.V.rows(), diag, o);
  ASSERT_GT(near.nonzeros(), 0);
  EXPECT_LE(beyond_reach(near), 1e-12);
  // Sites given as the in-memory fit derives them (W U_R, U_R): the same fit.
  cager::CorrectionSites sites;
  sites.points = s.W * s.cage.V;
  sites.unknowns = s.cage.V;
  const cager::CoordinateCorrections given =
      cager::fit_corrections(s.W, s.cages, s.X, s.cage.V, s.cage.V.rows(), diag, o, sites);
  EXPECT_EQ(given.columns, near.columns);
  EXPECT_EQ(given.points, near.points);
  // correction_sites: the vertices, then the faces' centroids (Green).
  const cager::CorrectionSites green =
      cager::correction_sites(s.P, s.cage.V, s.cage.F, s.cage.V.rows() + s.cage.F.rows());
  EXPECT_EQ(green.unknowns.rows(), s.cage.V.rows() + s.cage.F.rows());
  EXPECT_LT((green.unknowns.row(s.cage.V.rows()) -
             (s.cage.V.row(s.cage.F(0, 0)) + s.cage.V.row(s.cage.F(0, 1)) + s.cage.V.row(s.cage.F(0, 2))) / 3.0)
                .norm(),
            1e-15);
  // Face unknowns have no site without the faces: refused; so are bad sizes
  // and a negative radius.
  EXPECT_THROW(cager::fit_corrections(s.W, s.cages, s.X, s.cage.V, s.cage.V.rows() - 1, diag, o),
               cager::InvalidInputError);
  EXPECT_THROW(cager::correction_sites(s.P, s.cage.V, s.cage.F, s.cage.V.rows() + 1), cager::InvalidInputError);
  o.radius = -1;
  EXPECT_THROW(cager::check_correction_options(o), cager::InvalidInputError);
}

TEST(Corrections, TheSumsAreTheSameBitsWhateverTheChunk) {
  const Twisted s;
  const Eigen::VectorXi points = (Eigen::VectorXi(4) << 1, 3, 17, 40).finished();
  const Index m = s.W.cols();
  cager::CorrectionSums whole = cager::start_correction_sums(points, m);
  cager::add_correction_sums(whole, s.W, s.cages, s.X);
  for (Index chunk : {Index{1}, Index{7}}) {
    cager::CorrectionSums part = cager::start_correction_sums(points, m);
    for (Index t0 = 0; t0 < s.T; t0 += chunk) {
      const Index c = std::min(chunk, s.T - t0);
      cager::add_correction_sums(part, s.W, s.cages.middleCols(3 * t0, 3 * c), s.X.middleCols(3 * t0, 3 * c));
    }
    EXPECT_EQ(part.frames, s.T);
    EXPECT_EQ(std::memcmp(part.G.data(), whole.G.data(), sizeof(double) * static_cast<std::size_t>(whole.G.size())), 0);
    EXPECT_EQ(std::memcmp(part.B.data(), whole.B.data(), sizeof(double) * static_cast<std::size_t>(whole.B.size())), 0);
    EXPECT_EQ(std::memcmp(part.rho.data(), whole.rho.data(), sizeof(double) * static_cast<std::size_t>(whole.rho.size())), 0);
  }
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0);
}

TEST(Corrections, OnePassForTheWorstErrorsAndTheSumsGivesTheBitsOfTwoAndMergesBack) {
  // An encode's later rounds accumulate the last round's points while they
  // find this round's, then sum only the points new to them: the merged
  // sums must be the bits of sums of this round's points alone.
  const Twisted s;
  const Index m = s.W.cols();
  const Eigen::VectorXi last = (Eigen::VectorXi(4) << 1, 3, 17, 40).finished();
  const Eigen::VectorXi now = (Eigen::VectorXi(4) << 0, 3, 40, 41).finished();
  const Eigen::VectorXi fresh = (Eigen::VectorXi(2) << 0, 41).finished();
  Eigen::VectorXd worst_one = Eigen::VectorXd::Zero(s.P.rows()), worst_two = worst_one;
  cager::CorrectionSums fused = cager::start_correction_sums(last, m);
  cager::CorrectionSums extra = cager::start_correction_sums(fresh, m);
  cager::CorrectionSums alone = cager::start_correction_sums(now, m);
  for (Index t0 = 0; t0 < s.T; t0 += 5) {  // in chunks, as an encode reads
    const Index c = std::min<Index>(5, s.T - t0);
    const auto cages = s.cages.middleCols(3 * t0, 3 * c);
    const auto X = s.X.middleCols(3 * t0, 3 * c);
    cager::add_worst_errors_and_sums(worst_one, fused, s.W, cages, X);
    cager::add_worst_errors(worst_two, s.W, cages, X);
    cager::add_correction_sums(extra, s.W, cages, X);
    cager::add_correction_sums(alone, s.W, cages, X);
  }
  EXPECT_TRUE(same_bits(worst_one, worst_two));
  const cager::CorrectionSums merged = cager::merge_correction_sums(fused, extra, now);
  EXPECT_EQ(merged.points, now);
  EXPECT_EQ(merged.frames, s.T);
  EXPECT_TRUE(same_bits(merged.G, alone.G));
  EXPECT_TRUE(same_bits(merged.B, alone.B));
  EXPECT_TRUE(same_bits(merged.rho, alone.rho));
  // Points 3 and 40 do not follow their coordinates: their sums are not zero.
  EXPECT_GT(merged.B.col(1).norm(), 0.0);
  EXPECT_GT(merged.B.col(2).norm(), 0.0);
  // A point in neither, or points out of order, are refused.
  EXPECT_THROW(cager::merge_correction_sums(fused, extra, (Eigen::VectorXi(2) << 3, 5).finished()),
               cager::InvalidInputError);
  EXPECT_THROW(cager::merge_correction_sums(fused, extra, (Eigen::VectorXi(2) << 3, 1).finished()),
               cager::InvalidInputError);
  cager::CorrectionSums short_extra = cager::start_correction_sums(fresh, m);
  cager::add_correction_sums(short_extra, s.W, s.cages.leftCols(3), s.X.leftCols(3));
  EXPECT_THROW(cager::merge_correction_sums(fused, short_extra, now), cager::InvalidInputError);
}

TEST(Corrections, ThePointsToCorrectAreTheWorstAboveTheThreshold) {
  const Eigen::VectorXd worst = (Eigen::VectorXd(6) << 0.1, 0.5, 0.3, 0.05, 0.9, 0.3).finished();
  EXPECT_EQ(cager::points_to_correct(worst, 0.2, 0), (Eigen::VectorXi(4) << 1, 2, 4, 5).finished());
  EXPECT_EQ(cager::points_to_correct(worst, 0.2, 2), (Eigen::VectorXi(2) << 1, 4).finished());
  EXPECT_EQ(cager::points_to_correct(worst, 1.0, 0).size(), 0);
}

TEST(Corrections, BadInputIsRefused) {
  const Twisted s;
  const double diag = s.diagonal();
  cager::CorrectionOptions o = options(0.005);
  o.max_nonzeros = 4;
  EXPECT_THROW(cager::fit_corrections(s.W, s.cages, s.X, s.cage.V, s.cage.V.rows(), diag, o), cager::InvalidInputError);
  EXPECT_THROW(cager::fit_corrections(s.W, s.cages, s.X.leftCols(3), s.cage.V, s.cage.V.rows(), diag, options(0.005)),
               cager::InvalidInputError);
  cager::CoordinateCorrections c;
  c.points = (Eigen::VectorXi(2) << 5, 2).finished();  // not increasing
  c.offsets = (Eigen::VectorXi(3) << 0, 1, 2).finished();
  c.columns = (Eigen::VectorXi(2) << 0, 1).finished();
  c.values = (Eigen::VectorXf(2) << 0.5f, -0.5f).finished();
  Eigen::MatrixXd F = s.W;
  EXPECT_THROW(cager::add_corrections(c, F), cager::InvalidInputError);
  c.points << 2, 5;
  EXPECT_NO_THROW(cager::add_corrections(c, F));
  c.columns << 0, static_cast<int>(s.W.cols());  // out of range
  EXPECT_THROW(cager::add_corrections(c, F), cager::InvalidInputError);
  c.columns << 0, 1;
  c.values(1) = std::nanf("");
  EXPECT_THROW(cager::add_corrections(c, F), cager::InvalidInputError);
}

}  // namespace
