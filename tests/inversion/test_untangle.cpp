#include <cager/coordinates/coordinates.hpp>
#include <cager/errors.hpp>
#include <cager/inversion/untangle.hpp>
#include <cager/measures/fast_winding.hpp>
#include <cager/measures/self_intersection.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>

#include <cstring>

namespace {

using cager::Index;

Index outside(const Eigen::MatrixXd& C, const Eigen::MatrixXi& CF, const Eigen::MatrixXd& Q) {
  const Eigen::VectorXd w = cager::fast_winding_numbers(C, CF, Q).winding;
  return static_cast<Index>((w.array() <= 0.5).count());
}

Index crossings(const Eigen::MatrixXd& C, const Eigen::MatrixXi& CF) {
  return cager::self_intersections(C, CF).pairs.rows();
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// Points well inside an icosphere cage, in three frames: at rest (a valid
// cage), with a cap of the points bulging out past the cage's least-squares
// fit, and with the fitted cage folded: one vertex dragged across its ring,
// so that its faces cross their neighbours.
struct Tangles {
  cager::Mesh cage = cager::test::icosphere(1);
  Eigen::MatrixXd P = 0.8 * cager::test::icosphere(3).V;
  Eigen::MatrixXd W = cager::compute_coordinates(cage.V, cage.F, P);
  Eigen::MatrixXd Q;       // #P by 9
  Eigen::MatrixXd fitted;  // #V by 9
  Tangles() {
    Eigen::MatrixXd B = P;
    for (Index i = 0; i < P.rows(); ++i)
      if (P(i, 2) > 0.6) B.row(i) *= 1.3 * (P(i, 2) - 0.6) / 0.2 + 1.0;  // up to 1.04 at the pole
    Q.resize(P.rows(), 9);
    Q << P, B, P;
    fitted = W.colPivHouseholderQr().solve(Q);
    // Frame 2: vertex 0 dragged 1.6 of the way to a vertex two rings away.
    Index far = -1;
    double best = 0;
    for (Index v = 1; v < cage.V.rows(); ++v) {
      const double d = (cage.V.row(v) - cage.V.row(0)).norm();
      if (d > 0.5 && (far < 0 || d < best)) far = v, best = d;
    }
    auto C2 = fitted.middleCols(6, 3);
    C2.row(0) += 1.6 * (C2.row(far) - C2.row(0));
  }
  double diagonal() const { return (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm(); }
};

TEST(Untangle, UnfoldsTheFoldAndEnclosesTheBulgeAndLeavesAValidFrameAsItWas) {
  const Tangles g;
  ASSERT_EQ(crossings(g.fitted.leftCols(3), g.cage.F), 0);
  ASSERT_EQ(outside(g.fitted.leftCols(3), g.cage.F, g.Q.leftCols(3)), 0);
  const Index bulge = outside(g.fitted.middleCols(3, 3), g.cage.F, g.Q.middleCols(3, 3));
  const Index fold = crossings(g.fitted.middleCols(6, 3), g.cage.F);
  ASSERT_GT(bulge, 10) << "the fit encloses the bulge: the test would not test";
  ASSERT_GT(fold, 0) << "the dragged vertex folds nothing: the test would not test";

  cager::UntangleOptions o;
  o.max_change = 0;  // undoing the drag changes the reconstruction by much
  const cager::UntanglePrecomputation pre = cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o);
  Eigen::MatrixXd cages = g.fitted;
  const cager::UntangleResult r = cager::untangle_frames(pre, g.W, g.cage.F, cages, g.Q);
  EXPECT_EQ(r.outside_before(1), bulge);
  EXPECT_EQ(r.crossings_before(2), fold);
  for (Index t = 0; t < 3; ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    const Eigen::MatrixXd C = cages.middleCols(3 * t, 3), Qt = g.Q.middleCols(3 * t, 3);
    EXPECT_EQ(crossings(C, g.cage.F), 0);
    EXPECT_EQ(outside(C, g.cage.F, Qt), 0);
    EXPECT_EQ(r.crossings_after(t), 0);
    EXPECT_EQ(r.outside_after(t), 0);
  }
  // A valid frame is left as fitted, bit for bit; the others moved.
  EXPECT_EQ(r.rounds(0), 0);
  EXPECT_TRUE(same_bits(cages.leftCols(3), g.fitted.leftCols(3)));
  EXPECT_GE(r.rounds(1), 1);
  EXPECT_GE(r.rounds(2), 1);
  // The moves are small beside the shape: the bulge is 4% of the radius.
  const Eigen::VectorXd move = (cages.middleCols(3, 3) - g.fitted.middleCols(3, 3)).rowwise().norm();
  EXPECT_LT(move.maxCoeff(), 0.05 * g.diagonal());
  EXPECT_GT(move.maxCoeff(), 0.0);
}

TEST(Untangle, TheFilterKeepsTheReconstructionCloserThanUnfilteredMoves) {
  // Both unfold the folded frame; the filtered moves change the
  // points' reconstruction W C less.
  const Tangles g;
  const Eigen::MatrixXd fitted = g.fitted.middleCols(6, 3), Q = g.Q.middleCols(6, 3);
  double change[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    cager::UntangleOptions o;
    o.max_change = 0;
    o.stiffness = k == 0 ? 0.0 : 1.0;
    const cager::UntanglePrecomputation pre = cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o);
    EXPECT_EQ(pre.filter.size(), k == 0 ? 0 : g.W.cols() * g.W.cols());
    Eigen::MatrixXd C = fitted;
    const cager::UntangleResult r = cager::untangle_frames(pre, g.W, g.cage.F, C, Q);
    EXPECT_EQ(r.outside_after(0) + r.crossings_after(0), 0) << "stiffness " << o.stiffness;
    change[k] = (g.W * (C - fitted)).rowwise().norm().maxCoeff();
    EXPECT_GT(change[k], 0.0);
  }
  EXPECT_LT(change[1], change[0]);
}

TEST(Untangle, AFrameWhoseMoveChangesThePointsTooMuchKeepsItsFit) {
  const Tangles g;
  cager::UntangleOptions o;
  o.max_change = 0;
  const cager::UntanglePrecomputation free = cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o);
  Eigen::MatrixXd moved = g.fitted;
  const cager::UntangleResult r = cager::untangle_frames(free, g.W, g.cage.F, moved, g.Q);
  ASSERT_GT(r.change(2), 0.0);
  EXPECT_NEAR(r.change(2), (g.W * (moved - g.fitted).middleCols(6, 3)).rowwise().norm().maxCoeff() / g.diagonal(),
              1e-12);
  // A limit below the fold's change: that frame keeps its fit and its counts.
  o.max_change = 0.5 * r.change(2);
  const cager::UntanglePrecomputation limited = cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o);
  Eigen::MatrixXd cages = g.fitted;
  const cager::UntangleResult l = cager::untangle_frames(limited, g.W, g.cage.F, cages, g.Q);
  EXPECT_TRUE(same_bits(cages.middleCols(6, 3), g.fitted.middleCols(6, 3)));
  EXPECT_EQ(l.crossings_after(2), l.crossings_before(2));
  EXPECT_EQ(l.kept(2), 0.0);
  EXPECT_GT(l.rounds(2), 0);
}

TEST(Untangle, AFrameIsTheSameBitsAloneOrWithOthers) {
  const Tangles g;
  const cager::UntanglePrecomputation pre = cager::precompute_untangle(g.W, g.cage.F, g.diagonal());
  Eigen::MatrixXd all = g.fitted, alone = g.fitted.rightCols(3);
  cager::untangle_frames(pre, g.W, g.cage.F, all, g.Q);
  const Eigen::MatrixXd Q2 = g.Q.rightCols(3);
  cager::untangle_frames(pre, g.W, g.cage.F, alone, Q2);
  EXPECT_TRUE(same_bits(all.rightCols(3), alone));
}

TEST(Untangle, ZeroRoundsLeaveTheFitAndCountTheSame) {
  const Tangles g;
  cager::UntangleOptions o;
  o.rounds = 0;
  const cager::UntanglePrecomputation pre = cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o);
  Eigen::MatrixXd cages = g.fitted;
  const cager::UntangleResult r = cager::untangle_frames(pre, g.W, g.cage.F, cages, g.Q);
  EXPECT_TRUE(same_bits(cages, g.fitted));
  EXPECT_EQ(r.outside_after, r.outside_before);
  EXPECT_EQ(r.crossings_after, r.crossings_before);
  EXPECT_EQ(r.rounds.sum(), 0);
}

TEST(Untangle, RefusesBadInput) {
  const Tangles g;
  const Index V = g.cage.V.rows();
  const Eigen::MatrixXd fewer = g.W.leftCols(V - 1);
  EXPECT_THROW(cager::precompute_untangle(fewer, g.cage.F, g.diagonal()), cager::InvalidInputError);
  EXPECT_THROW(cager::precompute_untangle(g.W, g.cage.F, 0.0), cager::InvalidInputError);
  cager::UntangleOptions o;
  o.stiffness = -1;
  EXPECT_THROW(cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o), cager::InvalidInputError);
  o = {};
  o.step = 0;
  EXPECT_THROW(cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o), cager::InvalidInputError);
  o = {};
  o.spread = 1.5;
  EXPECT_THROW(cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o), cager::InvalidInputError);
  o = {};
  o.margin = -1;
  EXPECT_THROW(cager::precompute_untangle(g.W, g.cage.F, g.diagonal(), o), cager::InvalidInputError);
  const cager::UntanglePrecomputation pre = cager::precompute_untangle(g.W, g.cage.F, g.diagonal());
  Eigen::MatrixXd cages = g.fitted;
  const Eigen::MatrixXd Q2 = g.Q.leftCols(6);
  EXPECT_THROW(cager::untangle_frames(pre, g.W, g.cage.F, cages, Q2), cager::InvalidInputError);
  Eigen::MatrixXd few = g.fitted.topRows(V - 1);
  EXPECT_THROW(cager::untangle_frames(pre, g.W, g.cage.F, few, g.Q), cager::InvalidInputError);
}

}  // namespace
