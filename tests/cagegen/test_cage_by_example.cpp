// Caging by example: on shapes built in code that bend at a joint, the cage
// refined where the encode's error concentrates must lower max Linf at least
// twofold against the plain automatic cage of the same vertex count, stay a
// valid enclosing cage, and leave its frames' cages no worse than the plain
// cage's (folds, self-intersections, points outside). Encoded with the
// untangling, its cage animation is valid in every frame.

#include <cager/cagegen/cage_by_example.hpp>
#include <cager/cagegen/cagegen.hpp>
#include <cager/errors.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace cager {
namespace {

constexpr double kPi = 3.14159265358979323846;

double smoothstep(double a, double b, double x) {
  const double s = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return s * s * (3 - 2 * s);
}

/// Two boxes (2 x 0.4 x 0.4 together) joined at x = 0 by a hinge whose axis
/// is the top edge's line (z direction through (0, 0.2)); the right box turns
/// up to 90 degrees, blended over |x| < 0.1. T frames, 0 to 90 degrees.
Sequence hinge(const Mesh& m, Index T) {
  std::vector<Eigen::MatrixXd> frames;
  for (Index t = 0; t < T; ++t) {
    const double theta = 0.5 * kPi * static_cast<double>(t) / static_cast<double>(T - 1);
    Eigen::MatrixXd X = m.V;
    for (Index i = 0; i < X.rows(); ++i) {
      const double a = theta * smoothstep(-0.1, 0.1, m.V(i, 0));
      const double x = m.V(i, 0), y = m.V(i, 1) - 0.2;
      X(i, 0) = std::cos(a) * x - std::sin(a) * y;
      X(i, 1) = std::sin(a) * x + std::cos(a) * y + 0.2;
    }
    frames.push_back(X);
  }
  return make_sequence(frames);
}

/// Closed cylinder of radius r along x from -1 to 1: nx segments along,
/// na around, a fan at each end.
Mesh cylinder(double r, int nx, int na) {
  Mesh m;
  m.V.resize((nx + 1) * na + 2, 3);
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j < na; ++j) {
      const double u = 2 * kPi * j / na;
      m.V.row(i * na + j) << -1.0 + 2.0 * i / nx, r * std::cos(u), r * std::sin(u);
    }
  const int c0 = (nx + 1) * na, c1 = c0 + 1;
  m.V.row(c0) << -1, 0, 0;
  m.V.row(c1) << 1, 0, 0;
  std::vector<Eigen::Vector3i> f;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < na; ++j) {
      const int a = i * na + j, b = i * na + (j + 1) % na, c = a + na, d = b + na;
      f.emplace_back(a, c, d);
      f.emplace_back(a, d, b);
    }
  for (int j = 0; j < na; ++j) {
    f.emplace_back(c0, (j + 1) % na, j);
    f.emplace_back(c1, nx * na + j, nx * na + (j + 1) % na);
  }
  m.F.resize(static_cast<Index>(f.size()), 3);
  for (std::size_t k = 0; k < f.size(); ++k) m.F.row(static_cast<Index>(k)) = f[k].transpose();
  if (signed_volume(m.V, m.F) < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

/// The cylinder bent at its middle: the part past x = 0 turns about the z
/// axis by up to 90 degrees, blended over |x| < 0.25 (a knee). T frames.
Sequence bending(const Mesh& m, Index T) {
  std::vector<Eigen::MatrixXd> frames;
  for (Index t = 0; t < T; ++t) {
    const double theta = 0.5 * kPi * static_cast<double>(t) / static_cast<double>(T - 1);
    Eigen::MatrixXd X = m.V;
    for (Index i = 0; i < X.rows(); ++i) {
      const double a = theta * smoothstep(-0.25, 0.25, m.V(i, 0));
      const double x = m.V(i, 0), y = m.V(i, 1);
      X(i, 0) = std::cos(a) * x - std::sin(a) * y;
      X(i, 1) = std::sin(a) * x + std::cos(a) * y;
    }
    frames.push_back(X);
  }
  return make_sequence(frames);
}

void print_trace(const char* name, const CageByExampleResult& r) {
  for (std::size_t k = 0; k < r.trace.size(); ++k) {
    const CageByExampleTrial& t = r.trace[k];
    std::printf("[%s] round %zu: %s V %ld  L2 mean %.4g  Linf max %.4g  invalid frames %ld  broken %ld  "
                "outside max %ld  self-int. max %ld%s\n",
                name, k, t.built ? "built" : "failed", static_cast<long>(t.vertices), t.l2_mean, t.linf_max,
                static_cast<long>(t.frames_invalid), static_cast<long>(t.frames_broken),
                static_cast<long>(t.outside_max), static_cast<long>(t.self_intersections_max),
                static_cast<Index>(k) == r.chosen ? "  (chosen)" : "");
  }
}

/// The claims of the file comment for one shape and its motion.
void expect_twofold(const char* name, const Mesh& m, const Sequence& seq, Index vertices) {
  CageByExampleOptions o;
  o.cage.target_vertices = vertices;
  const CageByExampleResult r = cage_by_example(m.V, m.F, seq, o);
  print_trace(name, r);
  ASSERT_GE(r.trace.size(), 2u);
  const CageByExampleTrial& plain = r.trace.front();
  const CageByExampleTrial& best = r.trace[static_cast<std::size_t>(r.chosen)];
  EXPECT_LE(best.vertices, plain.vertices) << "the same vertex budget";
  EXPECT_GE(plain.linf_max / best.linf_max, 2.0)
      << "plain " << plain.linf_max << ", by example " << best.linf_max;
  // Every frame's cage, against the input frames: no more frames that fold
  // or intersect themselves, and fewer points outside, than the plain cage's.
  // (Neither is valid in every frame: the points the fit misses by more than
  // the cage's offset end outside.)
  EXPECT_LE(best.frames_broken, plain.frames_broken);
  EXPECT_LT(best.outside_max, plain.outside_max);
  const CageValidity v = check_generated_cage(r.cage.C, r.cage.CF, m.V);
  EXPECT_TRUE(v.ok()) << v.problem;
  EXPECT_EQ(r.cage.C.rows(), best.vertices);
  // The encode with --untangle: no frame's cage crosses itself, folds or
  // leaves a point outside, and the corrected error stays below the plain
  // cage's own.
  EncodeOptions eo;
  eo.untangle.enabled = true;
  const EncodeResult e = encode(seq, r.cage.C, r.cage.CF, eo);
  EXPECT_EQ(e.validity.frames_invalid, 0)
      << "points outside max " << e.validity.outside_max << ", crossing pairs max "
      << e.validity.self_intersections_max << ", folded points max " << e.validity.folded_max;
  std::printf("[%s] untangled: frames invalid %ld -> %ld, Linf max %.4g\n", name,
              static_cast<long>((e.untangle.crossings_before.array() > 0 || e.untangle.outside_before.array() > 0)
                                    .count()),
              static_cast<long>(e.validity.frames_invalid), e.measures.linf_max);
  EXPECT_GT(e.untangle.crossings_before.sum() + e.untangle.outside_before.sum(), 0)
      << "the fitted cages were valid: the untangling was not tested";
  EXPECT_LT(e.measures.linf_max, plain.linf_max);
}

TEST(CageByExample, HingeOfTwoBoxes) {
  const Mesh m = test::box(1.0, 0.2, 0.2, 40, 8, 8);
  expect_twofold("hinge", m, hinge(m, 10), 80);
}

TEST(CageByExample, BendingCylinder) {
  const Mesh m = cylinder(0.2, 60, 24);
  expect_twofold("cylinder", m, bending(m, 10), 80);
}

TEST(CageByExample, NoRoundsIsThePlainCage) {
  const Mesh m = test::box(1.0, 0.2, 0.2, 20, 4, 4);
  CageByExampleOptions o;
  o.cage.target_vertices = 30;
  o.iterations = 0;
  const CageByExampleResult r = cage_by_example(m.V, m.F, hinge(m, 4), o);
  CageGenOptions c;
  c.target_vertices = 30;
  const CageGenResult plain = build_cage(m.V, m.F, c);
  ASSERT_EQ(r.trace.size(), 1u);
  EXPECT_EQ(r.cage.C, plain.C);
  EXPECT_EQ(r.cage.CF, plain.CF);
}

TEST(CageByExample, RejectsAMismatchedSequence) {
  const Mesh m = test::box(1.0, 0.2, 0.2, 4, 2, 2);
  Sequence seq;
  seq.X = Eigen::MatrixXd::Zero(3, 6);
  CageByExampleOptions o;
  EXPECT_THROW(cage_by_example(m.V, m.F, seq, o), InvalidInputError);
  o.iterations = -1;
  EXPECT_THROW(cage_by_example(m.V, m.F, hinge(m, 3), o), InvalidInputError);
}

}  // namespace
}  // namespace cager
