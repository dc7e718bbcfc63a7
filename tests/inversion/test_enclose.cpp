#include <cager/coordinates/coordinates.hpp>
#include <cager/errors.hpp>
#include <cager/inversion/enclose.hpp>
#include <cager/measures/fast_winding.hpp>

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

// A sphere of points well inside an icosphere cage, and a frame where a cap
// of the points bulges out past the cage: the least-squares cage of that
// frame cannot follow the bulge (the coordinates are smooth) and leaves the
// cap outside.
struct Bulge {
  cager::Mesh cage = cager::test::icosphere(1);
  Eigen::MatrixXd P = 0.8 * cager::test::icosphere(3).V;
  Eigen::MatrixXd W = cager::compute_coordinates(cage.V, cage.F, P);
  Eigen::MatrixXd Q;  // #P by 6: the rest frame, then the bulge
  Eigen::MatrixXd fitted;
  Bulge() {
    Q.resize(P.rows(), 6);
    Q.leftCols(3) = P;
    Eigen::MatrixXd B = P;
    for (Index i = 0; i < P.rows(); ++i)
      if (P(i, 2) > 0.6) B.row(i) *= 1.3 * (P(i, 2) - 0.6) / 0.2 + 1.0;  // up to 1.04 at the pole
    Q.rightCols(3) = B;
    fitted = W.colPivHouseholderQr().solve(Q);
  }
  double diagonal() const { return (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm(); }
};

TEST(Enclose, BringsTheBulgeInsideAndMovesTheReconstructionLittle) {
  const Bulge b;
  const Index before = outside(b.fitted.middleCols(3, 3), b.cage.F, b.Q.middleCols(3, 3));
  ASSERT_GT(before, 10) << "the fit encloses the bulge: the test would not test";
  ASSERT_EQ(outside(b.fitted.leftCols(3), b.cage.F, b.Q.leftCols(3)), 0);
  const cager::EnclosePrecomputation pre = cager::precompute_enclose(b.W, b.diagonal());
  Eigen::MatrixXd cages = b.fitted;
  const cager::EncloseResult r = cager::enclose_frames(pre, b.cage.F, cages, b.Q);
  EXPECT_EQ(r.outside_before(0), 0);
  EXPECT_EQ(r.outside_before(1), before);
  EXPECT_EQ(r.outside_after(1), 0);
  EXPECT_EQ(r.reverted(1), 0);
  EXPECT_GE(r.rounds(1), 1);
  EXPECT_EQ(outside(cages.middleCols(3, 3), b.cage.F, b.Q.middleCols(3, 3)), 0);
  // A frame with nothing outside is left as fitted, bit for bit.
  EXPECT_EQ(r.rounds(0), 0);
  EXPECT_EQ(std::memcmp(cages.data(), b.fitted.data(), sizeof(double) * 3 * static_cast<std::size_t>(cages.rows())), 0);
  // The move changes the reconstruction far less than the cage's distance
  // to the points (0.2 of the radius): it moves faces near the bulge, and
  // the points follow them only in part.
  const Eigen::MatrixXd change = b.W * (cages.middleCols(3, 3) - b.fitted.middleCols(3, 3));
  EXPECT_LT(change.rowwise().norm().maxCoeff(), 0.05 * b.diagonal());
  EXPECT_GT(change.rowwise().norm().maxCoeff(), 0.0);
}

TEST(Enclose, AFrameIsTheSameBitsAloneOrWithOthers) {
  const Bulge b;
  const cager::EnclosePrecomputation pre = cager::precompute_enclose(b.W, b.diagonal());
  Eigen::MatrixXd both = b.fitted, alone = b.fitted.rightCols(3);
  cager::enclose_frames(pre, b.cage.F, both, b.Q);
  const Eigen::MatrixXd Q1 = b.Q.rightCols(3);
  cager::enclose_frames(pre, b.cage.F, alone, Q1);
  EXPECT_EQ(std::memcmp(both.rightCols(3).eval().data(), alone.data(), sizeof(double) * static_cast<std::size_t>(alone.size())), 0);
}

TEST(Enclose, ZeroRoundsLeaveTheFitAndCountTheSame) {
  const Bulge b;
  cager::EncloseOptions o;
  o.rounds = 0;
  const cager::EnclosePrecomputation pre = cager::precompute_enclose(b.W, b.diagonal(), o);
  Eigen::MatrixXd cages = b.fitted;
  const cager::EncloseResult r = cager::enclose_frames(pre, b.cage.F, cages, b.Q);
  EXPECT_EQ(r.outside_after, r.outside_before);
  EXPECT_EQ(cages, b.fitted);
}

TEST(Enclose, RefusesBadInput) {
  const Bulge b;
  EXPECT_THROW(cager::precompute_enclose(Eigen::MatrixXd(), 1.0), cager::InvalidInputError);
  EXPECT_THROW(cager::precompute_enclose(b.W, 0.0), cager::InvalidInputError);
  EXPECT_THROW(cager::precompute_enclose(b.W, 1.0, {.margin = -1.0}), cager::InvalidInputError);
  EXPECT_THROW(cager::precompute_enclose(b.W, 1.0, {.stiffness = 0.0}), cager::InvalidInputError);
  const cager::EnclosePrecomputation pre = cager::precompute_enclose(b.W, b.diagonal());
  Eigen::MatrixXd cages = b.fitted;
  EXPECT_THROW(cager::enclose_frames(pre, b.cage.F, cages, b.Q.leftCols(3)), cager::InvalidInputError);
  Eigen::MatrixXi bad = b.cage.F;
  bad(0, 0) = static_cast<int>(b.cage.V.rows());
  EXPECT_THROW(cager::enclose_frames(pre, bad, cages, b.Q), cager::InvalidInputError);
}

}  // namespace
