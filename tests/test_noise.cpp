#include <cager/errors.hpp>
#include <cager/noise.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using cager::Index;

cager::Sequence moving_points(Index n, Index T) {
  const Eigen::MatrixXd P = cager::test::random_points(n, -1.0, 1.0, 3);
  cager::Sequence s;
  s.X.resize(n, 3 * T);
  for (Index t = 0; t < T; ++t) {
    s.frame(t) = P;
    s.frame(t).col(0).array() += 0.1 * static_cast<double>(t);
  }
  return s;
}

TEST(Noise, EveryDisplacementIsWithinSigmaOfTheDiagonalAndFillsTheBall) {
  const cager::Sequence clean = moving_points(5000, 3);
  const double sigma = 0.3e-2;
  const cager::Sequence noisy = cager::add_noise(clean, sigma, 42);
  const double radius = sigma * cager::bounding_box_diagonal(clean.frame(0));
  ASSERT_EQ(noisy.X.rows(), clean.X.rows());
  ASSERT_EQ(noisy.X.cols(), clean.X.cols());
  for (Index t = 0; t < 3; ++t) {
    const Eigen::MatrixXd d = noisy.frame(t) - clean.frame(t);
    const Eigen::VectorXd len = d.rowwise().norm();
    EXPECT_LE(len.maxCoeff(), radius * (1 + 1e-12));
    EXPECT_GT(len.maxCoeff(), 0.99 * radius);
    // Uniform in the ball: E|d| = 3/4 R, E d = 0.
    EXPECT_NEAR(len.mean(), 0.75 * radius, 0.02 * radius);
    EXPECT_LT(d.colwise().mean().norm(), 0.03 * radius);
  }
  // Frames get independent draws.
  EXPECT_GT(((noisy.frame(1) - clean.frame(1)) - (noisy.frame(0) - clean.frame(0))).norm(), 0.0);
}

TEST(Noise, SeedDeterminesTheNoise) {
  const cager::Sequence clean = moving_points(200, 2);
  EXPECT_EQ(cager::add_noise(clean, 0.01, 7).X, cager::add_noise(clean, 0.01, 7).X);
  EXPECT_NE(cager::add_noise(clean, 0.01, 7).X, cager::add_noise(clean, 0.01, 8).X);
  EXPECT_EQ(cager::add_noise(clean, 0.0, 7).X, clean.X);
}

TEST(Noise, RadiusFollowsTheReferenceFrameDiagonal) {
  cager::Sequence clean = moving_points(2000, 2);
  clean.frame(1) *= 10.0;  // frame 1 is ten times larger
  const cager::Sequence a = cager::add_noise(clean, 0.01, 5, 0);
  const cager::Sequence b = cager::add_noise(clean, 0.01, 5, 1);
  const double ra = 0.01 * cager::bounding_box_diagonal(clean.frame(0));
  // The larger frame gets the reference frame's radius, not its own.
  EXPECT_LE((a.frame(1) - clean.frame(1)).rowwise().norm().maxCoeff(), ra * (1 + 1e-12));
  EXPECT_NEAR((b.X - clean.X).norm() / (a.X - clean.X).norm(), 10.0, 1e-9);
}

TEST(Noise, RejectsBadArguments) {
  const cager::Sequence clean = moving_points(10, 2);
  EXPECT_THROW(cager::add_noise(clean, -0.1, 1), cager::InvalidInputError);
  EXPECT_THROW(cager::add_noise(clean, std::nan(""), 1), cager::InvalidInputError);
  EXPECT_THROW(cager::add_noise(clean, 0.1, 1, 2), cager::InvalidInputError);
}

}  // namespace
