#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

namespace {

TEST(ExactReference, Float32RoundingIsRecognisedAndReplaced) {
  const Eigen::MatrixXd V = cager::test::random_points(200, -3.0, 3.0, 41);
  const Eigen::MatrixXd rounded = V.cast<float>().cast<double>();
  ASSERT_GT((rounded - V).cwiseAbs().maxCoeff(), 0.0);  // the rounding does change them
  EXPECT_TRUE(cager::is_float32_rounding(rounded, V));
  EXPECT_TRUE(cager::is_float32_rounding(V, V));
  Eigen::MatrixXd moved = rounded;
  moved(17, 1) += 1e-5 * std::abs(V(17, 1));  // far above float32 rounding
  EXPECT_FALSE(cager::is_float32_rounding(moved, V));
  EXPECT_FALSE(cager::is_float32_rounding(rounded.topRows(10), V));

  // Through a real point cache: frame 1 holds V, frame 0 another pose.
  cager::Sequence seq;
  seq.X.resize(V.rows(), 6);
  seq.X << 1.5 * V, V;
  const std::string path = (std::filesystem::temp_directory_path() / "cager_exact_reference.pc2").string();
  cager::write_pc2(path, seq.X);
  cager::Sequence read = cager::read_pc2(path);
  std::remove(path.c_str());
  EXPECT_FALSE(cager::use_exact_reference(read, V, 0));
  EXPECT_NE(Eigen::MatrixXd(read.frame(1)), V);
  EXPECT_TRUE(cager::use_exact_reference(read, V, 1));
  EXPECT_EQ(Eigen::MatrixXd(read.frame(1)), V);
  EXPECT_FALSE(cager::use_exact_reference(read, V, 2));  // out of range: untouched
}

}  // namespace
