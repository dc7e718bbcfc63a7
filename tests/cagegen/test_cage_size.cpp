#include <cager/cagegen/cage_size.hpp>
#include <cager/cagegen/cagegen.hpp>
#include <cager/demo.hpp>
#include <cager/errors.hpp>
#include <cager/pipeline.hpp>

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <set>

namespace {

using cager::CageSizeGoal;
using cager::CageSizeOptions;
using cager::CageSizeTrial;
using cager::Index;

// A model of the builder and the encoder: error ~ 1 / size, bytes ~ size.
CageSizeTrial model(Index n) {
  CageSizeTrial t;
  t.vertices = n + n % 7;  // "about" the target
  t.linf_max = 1.0 / static_cast<double>(t.vertices);
  t.l2_mean = 0.1 * t.linf_max;
  t.bytes = static_cast<std::size_t>(100 * t.vertices);
  return t;
}

TEST(CageSize, ErrorTargetFindsTheSmallestSizeWithinTheResolution) {
  std::set<Index> asked;
  const auto evaluate = [&](Index n) {
    EXPECT_TRUE(asked.insert(n).second) << "size " << n << " evaluated twice";
    return model(n);
  };
  for (const double target : {1.0 / 150, 1.0 / 700, 1.0 / 1900}) {
    asked.clear();
    const CageSizeOptions o{.goal = CageSizeGoal::linf, .target = target, .max_trials = 12, .resolution = 0.05};
    const cager::CageSizeResult r = cager::search_cage_size(evaluate, o);
    ASSERT_TRUE(r.met) << target;
    const CageSizeTrial& c = r.trials[static_cast<std::size_t>(r.chosen)];
    EXPECT_LE(c.linf_max, target);
    // No tried size with fewer vertices meets it, and the bracket is tight:
    // some tried size within the resolution below the choice misses it.
    bool tight = false;
    for (const CageSizeTrial& t : r.trials) {
      if (t.vertices < c.vertices) {
        EXPECT_FALSE(t.meets);
      }
      if (!t.meets && t.target_vertices >= c.target_vertices * 0.94) tight = true;
    }
    EXPECT_TRUE(tight) << target;
    EXPECT_LE(r.trials.size(), 12u);
  }
}

TEST(CageSize, MeanL2TargetUsesTheMeanError) {
  const CageSizeOptions o{.goal = CageSizeGoal::l2, .target = 0.1 / 300, .max_trials = 12};
  const cager::CageSizeResult r = cager::search_cage_size(model, o);
  ASSERT_TRUE(r.met);
  EXPECT_LE(r.trials[static_cast<std::size_t>(r.chosen)].l2_mean, o.target);
  EXPECT_GT(r.trials[static_cast<std::size_t>(r.chosen)].linf_max, o.target);  // Linf is not the goal
}

TEST(CageSize, ByteBudgetFindsTheMostAccurateCageThatFits) {
  const CageSizeOptions o{.goal = CageSizeGoal::bytes, .target = 61000, .start_vertices = 100,
                          .max_trials = 12, .resolution = 0.02};
  const cager::CageSizeResult r = cager::search_cage_size(model, o);
  ASSERT_TRUE(r.met);
  const CageSizeTrial& c = r.trials[static_cast<std::size_t>(r.chosen)];
  EXPECT_LE(c.bytes, 61000u);
  for (const CageSizeTrial& t : r.trials)
    if (t.meets) {
      EXPECT_GE(t.linf_max, c.linf_max);
    }
  EXPECT_GT(c.vertices, 560);  // within 2% of the 610 that fit
}

TEST(CageSize, UnreachableGoalsChooseTheClosestAndSaySo) {
  // No size in range reaches the error: the largest (most accurate) is chosen.
  CageSizeOptions o{.goal = CageSizeGoal::linf, .target = 1e-6, .max_vertices = 1000};
  cager::CageSizeResult r = cager::search_cage_size(model, o);
  EXPECT_FALSE(r.met);
  EXPECT_EQ(r.trials[static_cast<std::size_t>(r.chosen)].target_vertices, 1000);
  // No size fits the budget: the smallest file is chosen.
  o = {.goal = CageSizeGoal::bytes, .target = 10, .min_vertices = 60};
  r = cager::search_cage_size(model, o);
  EXPECT_FALSE(r.met);
  EXPECT_EQ(r.trials[static_cast<std::size_t>(r.chosen)].target_vertices, 60);
}

TEST(CageSize, TrialBudgetIsKept) {
  int calls = 0;
  const auto evaluate = [&](Index n) { ++calls; return model(n); };
  const CageSizeOptions o{.goal = CageSizeGoal::linf, .target = 1.0 / 1234, .max_trials = 3, .resolution = 0.0};
  const cager::CageSizeResult r = cager::search_cage_size(evaluate, o);
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(r.trials.size(), 3u);
}

TEST(CageSize, RejectsBadOptions) {
  EXPECT_THROW(cager::search_cage_size(model, {.target = 0.0}), cager::InvalidInputError);
  EXPECT_THROW(cager::search_cage_size(model, {.target = 0.1, .min_vertices = 3}), cager::InvalidInputError);
  EXPECT_THROW(cager::search_cage_size(model, {.target = 0.1, .min_vertices = 500, .max_vertices = 400}),
               cager::InvalidInputError);
  EXPECT_THROW(cager::search_cage_size(model, {.target = 0.1, .max_trials = 0}), cager::InvalidInputError);
}

TEST(CageSize, DemoShapeSmallestAutomaticCageMeetingAnError) {
  // The real builder and encoder on the demo bar.
  const cager::DemoScene demo = cager::make_demo_scene({.frames = 12, .resolution = 24});
  const cager::EncodeOptions eo{.solver = cager::Solver::lsq};
  const auto evaluate = [&](Index n) {
    cager::CageGenOptions g;
    g.target_vertices = n;
    const cager::CageGenResult cage = cager::build_cage(demo.shape.V, demo.shape.F, g);
    const cager::EncodeResult e = cager::encode(demo.sequence, cage.C, cage.CF, eo);
    CageSizeTrial t;
    t.vertices = cage.C.rows();
    t.l2_mean = e.measures.l2_mean;
    t.linf_max = e.measures.linf_max;
    return t;
  };
  const CageSizeTrial small = evaluate(16), large = evaluate(64);
  // Between the two when the larger cage fits better (g++ builds); the
  // automatic cages differ between compilers (CGAL's arithmetic), and where
  // the 64-vertex cage fits worse (clang) a target both ends meet, so that
  // the search must still succeed and choose no larger size than needed.
  const double target = large.linf_max < small.linf_max ? 0.5 * (small.linf_max + large.linf_max)
                                                        : 1.001 * std::max(small.linf_max, large.linf_max);
  const CageSizeOptions o{.goal = CageSizeGoal::linf, .target = target, .min_vertices = 16,
                          .max_vertices = 64, .start_vertices = 32, .max_trials = 5};
  const cager::CageSizeResult r = cager::search_cage_size(evaluate, o);
  ASSERT_TRUE(r.met);
  const CageSizeTrial& c = r.trials[static_cast<std::size_t>(r.chosen)];
  EXPECT_LE(c.linf_max, target);
  for (const CageSizeTrial& t : r.trials)
    if (t.vertices < c.vertices) {
      EXPECT_FALSE(t.meets) << t.target_vertices;
    }
}

}  // namespace
