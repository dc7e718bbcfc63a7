// Cage validity of the real encodes (skipped when ../shared/data is absent):
// the fast winding numbers classify every point of every frame as the exact
// solid-angle sum does, on the decoded points and on the input frames, and
// the per-frame figures are printed for the record.

#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/measures/contacts.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/measures/validity.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <iostream>

namespace {

class DatasetValidity : public ::testing::TestWithParam<std::string> {};

void print(const std::string& name, const std::string& what, const cager::ValidityResult& r) {
  std::cout << name << " (" << what << "): frames invalid " << r.frames_invalid << " of " << r.outside.size()
            << "; outside max " << r.outside_max << " mean " << r.outside_mean << "; folded max " << r.folded_max
            << " mean " << r.folded_mean << "; self-intersections max " << r.self_intersections_max << " mean "
            << r.self_intersections_mean << "; winding [" << r.winding_min_all << ", " << r.winding_max_all
            << "]; exact evaluations " << r.exact_evaluations.sum() << "\n  per frame outside/folded/pairs/wmin/wmax:";
  for (cager::Index t = 0; t < r.outside.size(); ++t)
    std::cout << " " << t << ":" << r.outside(t) << "/" << r.folded(t) << "/" << r.self_intersections(t) << "/"
              << r.winding_min(t) << "/" << r.winding_max(t);
  std::cout << "\n";
  for (const cager::Index t : {cager::Index{18}, r.outside.size() - 1})
    if (t < r.outside.size())
      std::cout << "  frame " << t << ": outside " << r.outside(t) << ", covered twice " << r.covered_twice(t)
                << ", inverted " << r.inverted(t) << ", pairs " << r.self_intersections(t) << ", winding ["
                << r.winding_min(t) << ", " << r.winding_max(t) << "]\n";
  if (r.worst_error_frame >= 0)
    std::cout << "  worst error " << r.worst_error << " (" << r.worst_error_fraction << " of the diagonal) at point "
              << r.worst_error_point << ", frame " << r.worst_error_frame << "\n";
}

TEST_P(DatasetValidity, FastClassificationIsTheExactOne) {
  const std::string dir = cager::test::shared_dataset(GetParam());
  if (dir.empty()) GTEST_SKIP() << "dataset " << GetParam() << " not present";
  const cager::Mesh cage = cager::read_obj(dir + "/cage.obj");
  const cager::Sequence seq = cager::read_pc2(dir + "/animation.pc2");
  const cager::EncodeResult e = cager::encode(seq, cage.V, cage.F, {.compute_measures = false});
  const Eigen::MatrixXd cages = e.cages.topRows(cage.V.rows());
  const Eigen::MatrixXd Q = e.W * e.cages;
  const cager::ValidityResult decoded = cager::cage_validity(cages, cage.F, Q, seq.X);
  const cager::ValidityResult input = cager::cage_validity(cages, cage.F, seq.X);
  print(GetParam(), "decoded points", decoded);
  print(GetParam(), "input frames", input);
  ASSERT_EQ(decoded.outside.size(), seq.frames());
  // Every frame against the exact sum would take seconds: the last frame and every seventh.
  for (cager::Index t = 0; t < seq.frames(); ++t) {
    if (t % 7 != 0 && t != seq.frames() - 1) continue;
    const Eigen::VectorXd w = cager::winding_numbers(cages.middleCols(3 * t, 3), cage.F, Q.middleCols(3 * t, 3));
    EXPECT_EQ(decoded.outside(t), (w.array() <= 0.5).count()) << "frame " << t;
    EXPECT_EQ(decoded.covered_twice(t), (w.array() >= 1.5).count()) << "frame " << t;
    EXPECT_EQ(decoded.inverted(t), (w.array() <= -0.5).count()) << "frame " << t;
    EXPECT_NEAR(decoded.winding_min(t), w.minCoeff(), 1e-9) << "frame " << t;
    EXPECT_NEAR(decoded.winding_max(t), w.maxCoeff(), 1e-9) << "frame " << t;
  }
  // The worst error is the largest point distance of all frames.
  double worst = 0;
  for (cager::Index t = 0; t < seq.frames(); ++t)
    worst = std::max(worst, (Q.middleCols(3 * t, 3) - seq.frame(t)).rowwise().norm().maxCoeff());
  EXPECT_DOUBLE_EQ(decoded.worst_error, worst);
  EXPECT_DOUBLE_EQ((Q.middleCols(3 * decoded.worst_error_frame, 3).row(decoded.worst_error_point) -
                    seq.frame(decoded.worst_error_frame).row(decoded.worst_error_point)).norm(),
                   worst);
}

INSTANTIATE_TEST_SUITE_P(SharedData, DatasetValidity, ::testing::Values("horse-gallop", "samba"));

// docs/benchmarks.md, "Cage validity": on horse-gallop's cage.obj with least
// squares, the rotated term (global, mu 1) leaves 2 points outside in the
// worst frame against 366, 200 self-intersecting pairs against 1,431, and
// halves the edge stretch p95, for 1.4 times the mean L2.
TEST(RotatedTermData, HorseGallopCageTanglesFarLess) {
  const std::string dir = cager::test::shared_dataset("horse-gallop");
  if (dir.empty()) GTEST_SKIP() << "dataset horse-gallop not present";
  const cager::Mesh cage = cager::read_obj(dir + "/cage.obj");
  const cager::Sequence seq = cager::read_pc2(dir + "/animation.pc2");
  cager::EncodeOptions base;
  base.solver = cager::Solver::lsq;
  const cager::EncodeResult lap = cager::encode(seq, cage.V, cage.F, base);
  cager::EncodeOptions o = base;
  o.term = cager::TermKind::rotated;
  o.inversion.regularization = cager::Regularization::global;
  o.inversion.mu = 1.0;
  const cager::EncodeResult rot = cager::encode(seq, cage.V, cage.F, o);
  print("horse-gallop", "laplacian, input frames", lap.validity);
  print("horse-gallop", "rotated, input frames", rot.validity);
  EXPECT_LE(20 * rot.validity.outside_max, lap.validity.outside_max);
  EXPECT_LE(5 * rot.validity.self_intersections_max, lap.validity.self_intersections_max);
  EXPECT_LE(2 * rot.validity.folded_max, lap.validity.folded_max);
  EXPECT_LT(2 * rot.measures.edge_stretch_p95, lap.measures.edge_stretch_p95);
  EXPECT_LT(rot.measures.jitter_ratio, lap.measures.jitter_ratio);
  EXPECT_LT(rot.measures.l2_mean, 1.5 * lap.measures.l2_mean);
}

// The worst point error of horse-gallop, with the provided cage and with the
// default encode, lies in a contact: the chest and the inner foreleg, close at
// the reference with air between, pulled apart by the gallop (the armpit of
// docs/benchmarks.md); and the contacts of the whole sequence hold it.
TEST(DatasetContacts, HorseGallopsWorstPointIsInTheArmpitsContact) {
  const std::string dir = cager::test::shared_dataset("horse-gallop");
  if (dir.empty()) GTEST_SKIP() << "dataset horse-gallop not present";
  const cager::Mesh ref = cager::read_obj(dir + "/reference.obj");
  const cager::Mesh cage = cager::read_obj(dir + "/cage.obj");
  const cager::Sequence seq = cager::read_pc2(dir + "/animation.pc2");
  cager::EncodeOptions plain;
  plain.corrections.linf = 0.0;  // the cages' own fit, whose worst point the contact holds
  const cager::EncodeResult e = cager::encode(seq, cage.V, cage.F, plain);
  const cager::Index worst = e.measures.worst_point;
  ASSERT_GE(worst, 0);
  const cager::ContactResult all = cager::find_contacts(ref.V, ref.F, seq.X);
  std::cout << "horse-gallop: " << all.close_pairs << " close pairs, " << all.moving_apart << " moving apart, "
            << all.pairs.size() << " contacts in " << all.regions.size() << " regions; worst point " << worst
            << " at frame " << e.measures.worst_frame << "\n";
  ASSERT_FALSE(all.regions.empty());
  // The worst point is in the first region, the one that moves apart most.
  std::size_t k = 0;
  while (k < all.pairs.size() && all.pairs[k].i != worst && all.pairs[k].j != worst) ++k;
  ASSERT_LT(k, all.pairs.size()) << "the worst point is in no contact";
  EXPECT_EQ(all.region_of_pair[k], 0);
  // Asked about the worst point at its frame alone, as encode's report does.
  cager::ContactOptions o;
  o.points = {worst};
  const cager::ContactResult at = cager::find_contacts(ref.V, ref.F, seq.frame(e.measures.worst_frame), o);
  const cager::ContactPair p = cager::widest_contact_of(at, worst);
  ASSERT_GE(p.i, 0);
  EXPECT_LT(p.rest, 0.03 * at.diagonal);
  EXPECT_GT(p.widest - p.rest, 0.05 * at.diagonal);
  const cager::Index other = p.i == worst ? p.j : p.i;
  bool among_all = false;
  for (const cager::ContactPair& q : all.pairs)
    among_all = among_all || ((q.i == worst && q.j == other) || (q.j == worst && q.i == other));
  EXPECT_TRUE(among_all);
}

}  // namespace

// Corrected coordinates free the armpit: with the provided cage and full
// least squares, max Linf 5.2% of the diagonal (the chest point 2397 that
// the foreleg drags), and under 1% once the points above 0.45% get their
// coordinates corrected (measured 0.46%, mean L2 0.28 -> 0.10%;
// docs/benchmarks.md, "Corrected coordinates").
TEST(DatasetCorrections, HorseGallopsArmpitFollowsOnceItsCoordinatesAreCorrected) {
  const std::string dir = cager::test::shared_dataset("horse-gallop");
  if (dir.empty()) GTEST_SKIP() << "dataset horse-gallop not present";
  const cager::Mesh cage = cager::read_obj(dir + "/cage.obj");
  const cager::Sequence seq = cager::read_pc2(dir + "/animation.pc2");
  cager::EncodeOptions o;
  o.solver = cager::Solver::lsq;
  o.inversion.regularization = cager::Regularization::none;
  o.compute_validity = false;
  o.corrections.linf = 0.0;
  const cager::EncodeResult plain = cager::encode(seq, cage.V, cage.F, o);
  o.corrections.linf = 0.0045;
  const cager::EncodeResult corrected = cager::encode(seq, cage.V, cage.F, o);
  std::cout << "horse-gallop, provided cage, lsq: Linf max " << plain.measures.linf_max << " -> "
            << corrected.measures.linf_max << ", L2 mean " << plain.measures.l2_mean << " -> "
            << corrected.measures.l2_mean << "; " << corrected.corrections.size() << " points corrected, "
            << corrected.corrections.nonzeros() << " nonzeros\n";
  ASSERT_GT(plain.measures.linf_max, 0.04) << "the armpit already follows: the test would not test";
  EXPECT_LT(corrected.measures.linf_max, 0.01);
  EXPECT_LT(corrected.measures.l2_mean, 0.5 * plain.measures.l2_mean);
  EXPECT_GT(corrected.corrections.size(), 0);
  EXPECT_LT(corrected.corrections.size(), seq.points() / 4) << "a sparse change, not new weights for every point";
}
