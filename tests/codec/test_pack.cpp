#include <cager/codec/pack.hpp>
#include <cager/coordinates/coordinates.hpp>
#include <cager/errors.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace cager {
namespace {

namespace fs = std::filesystem;

/// Points inside a twisting cage, moved by MVC of that cage plus a little
/// noise (so that the fit has an error for quantisation to add to), and
/// their encoding.
struct Encoded {
  Mesh mesh, cage;
  Sequence frames;
  EncodeResult result;
  Index reference = 0;

  Encoded() {
    const Mesh sphere = test::icosphere(2);
    mesh.V = 0.7 * sphere.V;
    mesh.F = sphere.F;
    const Mesh ico = test::icosphere(1);
    cage.V = 1.3 * ico.V;
    cage.F = ico.F;
    const Index T = 8;
    const Eigen::MatrixXd cages = test::animate_cage(cage.V, T, "twist");
    const Eigen::MatrixXd F = compute_coordinates(cage.V, cage.F, mesh.V, {});
    frames.X = F * cages + 1e-3 * test::random_points(mesh.V.rows(), -1, 1, 5).replicate(1, T);
    frames.X.leftCols(3) = mesh.V;  // the reference frame is the mesh
    frames.fps = 25.0;
    frames.start_frame = 3.0;
    result = encode(frames, cage.V, cage.F, {});
  }

  PackPlan plan(int bits, double linf_budget = PackPlanOptions{}.max_linf_increase) const {
    return plan_pack(result, mesh.F, cage, frames, {}, reference, {.bits = bits, .max_linf_increase = linf_budget});
  }
  /// The measures of `cages` quantised with `bits` and `levels`, row steps as `like` chose.
  SequenceMeasures quantised(const PackPlan& like, int bits, std::int64_t levels) const {
    PackOptions o = like.options;
    o.bits = bits;
    o.levels = levels;
    return measure_sequence(result.W, quantised_cages(result.cages, cage.V.rows(), o), frames.X, cage.V, cage.F,
                            frames.frame(reference));
  }
};

const Encoded& encoded() {
  static const Encoded e;
  return e;
}

/// A scratch file removed at the end of the test.
struct ScratchFile {
  std::string path;
  explicit ScratchFile(const std::string& name)
      : path((fs::temp_directory_path() / (name + "." + std::to_string(::getpid()) + ".cager")).string()) {}
  ~ScratchFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};

TEST(PlanPack, TheSearchKeepsTheFewestBitsAndLevelsWithinTheBudget) {
  const Encoded& e = encoded();
  const PackPlan plan = e.plan(0);
  const double l2 = e.result.measures.l2_mean;
  ASSERT_GT(l2, 0);
  EXPECT_TRUE(plan.searched);
  EXPECT_TRUE(plan.within_budget);
  EXPECT_EQ(plan.encode_l2_mean, l2);
  EXPECT_LE(plan.measures.l2_mean, 1.01 * l2);
  const double linf = e.result.measures.linf_max;
  EXPECT_EQ(plan.encode_linf_max, linf);
  EXPECT_LE(plan.measures.linf_max, 1.02 * linf);
  const int b = plan.options.bits;
  ASSERT_GE(b, 6);
  ASSERT_LE(b, 24);
  // The levels lie between those of one bit less (which miss a budget,
  // unless the search started there) and those of b bits.
  const std::int64_t levels = plan.options.levels;
  EXPECT_GT(levels, (std::int64_t{1} << (b - 1)) - 1);
  EXPECT_LE(levels, (std::int64_t{1} << b) - 1);
  if (b > 6) {
    const SequenceMeasures fewer = e.quantised(plan, b - 1, 0);
    EXPECT_TRUE(fewer.l2_mean > 1.01 * l2 || fewer.linf_max > 1.02 * linf);
  }
  // What was measured is what the quantisation gives.
  EXPECT_EQ(e.quantised(plan, b, levels).l2_mean, plan.measures.l2_mean);
  EXPECT_EQ(pack_budget_warning(plan), "");
}

TEST(PlanPack, EachBudgetHoldsAndOneBitLessMissesOne) {
  const Encoded& e = encoded();
  const double inf = std::numeric_limits<double>::infinity();
  const double l2 = e.result.measures.l2_mean, linf = e.result.measures.linf_max;
  struct Case {
    double linf_budget;
    PackPlan plan;
  };
  std::vector<Case> cases;
  for (const double budget : {inf, 0.02, 0.001}) cases.push_back({budget, e.plan(0, budget)});
  for (const Case& c : cases) {
    SCOPED_TRACE("Linf budget " + std::to_string(c.linf_budget));
    const auto within = [&](const SequenceMeasures& q) {
      return q.l2_mean <= 1.01 * l2 && q.linf_max <= (1.0 + c.linf_budget) * linf;
    };
    EXPECT_TRUE(c.plan.within_budget);
    EXPECT_TRUE(within(c.plan.measures));
    EXPECT_EQ(c.plan.encode_linf_max, linf);
    EXPECT_EQ(c.plan.budget.max_linf_increase, c.linf_budget);
    // The fewest bits: with one bit less (all its levels) a budget is missed.
    const int b = c.plan.options.bits;
    if (b > 6) {
      EXPECT_FALSE(within(e.quantised(c.plan, b - 1, 0)));
    }
  }
  // A tighter budget never keeps fewer levels (bits, then levels within
  // them) under the same quantisation policy: the search on a stricter rule
  // only ever moves up.
  const auto levels = [](const PackPlan& p) {
    return p.options.levels > 0 ? p.options.levels : (std::int64_t{1} << p.options.bits) - 1;
  };
  for (std::size_t i = 0; i + 1 < cases.size(); ++i) {
    const PackPlan &looser = cases[i].plan, &tighter = cases[i + 1].plan;
    if ((looser.options.influence.size() > 0) == (tighter.options.influence.size() > 0)) {
      EXPECT_GE(levels(tighter), levels(looser));
    }
  }
  // With no limit on the mean, 6 bits (the first tried) would do; the Linf's
  // budget alone takes more where 6 bits miss it.
  const PackPlan mean_free = plan_pack(e.result, e.mesh.F, e.cage, e.frames, {}, e.reference,
                                       {.max_l2_increase = inf, .max_linf_increase = 0.02});
  const PackPlan nothing = plan_pack(e.result, e.mesh.F, e.cage, e.frames, {}, e.reference,
                                     {.max_l2_increase = inf, .max_linf_increase = inf});
  EXPECT_EQ(nothing.options.bits, 6);
  ASSERT_GT(e.quantised(mean_free, 6, 0).linf_max, 1.02 * linf);
  EXPECT_GT(mean_free.options.bits, 6);
  EXPECT_LE(mean_free.measures.linf_max, 1.02 * linf);
  EXPECT_THROW(plan_pack(e.result, e.mesh.F, e.cage, e.frames, {}, e.reference, {.max_linf_increase = -1}),
               InvalidInputError);
  EXPECT_THROW(plan_pack(e.result, e.mesh.F, e.cage, e.frames, {}, e.reference, {.max_l2_increase = -0.5}),
               InvalidInputError);
}

TEST(PlanPack, FixedBitsAreKeptAndTheArchiveIsTheEncoding) {
  const Encoded& e = encoded();
  const PackPlan plan = e.plan(9);
  EXPECT_FALSE(plan.searched);
  EXPECT_EQ(plan.options.bits, 9);
  EXPECT_EQ(plan.options.levels, 0);
  EXPECT_EQ(pack_budget_warning(plan), "");  // nothing was searched
  const CagerArchive& a = plan.archive;
  EXPECT_EQ(a.reference_points, e.frames.frame(e.reference));
  EXPECT_EQ(a.reference_faces, e.mesh.F);
  EXPECT_EQ(a.cage_vertices, e.cage.V);
  EXPECT_EQ(a.cages, e.result.cages);
  EXPECT_EQ(a.fps, 25.0);
  EXPECT_EQ(a.start_frame, 3.0);
  // The bytes are the archive packed with the options chosen.
  EXPECT_EQ(plan.bytes, pack_cager(a, plan.options));
  const CagerArchive back = unpack_cager(plan.bytes, "plan");
  EXPECT_EQ(back.cages, quantised_cages(a.cages, a.cage_vertices.rows(), plan.options));
}

TEST(PlanPack, AMissedBudgetIsWarnedAbout) {
  PackPlan plan;
  plan.searched = true;
  plan.within_budget = false;
  plan.options.bits = 24;
  plan.encode_l2_mean = 1e-3;
  plan.measures.l2_mean = 1.5e-3;
  plan.encode_linf_max = plan.measures.linf_max = 1e-2;
  EXPECT_EQ(pack_budget_warning(plan),
            "--pack: quantisation at 24 bits, the most, adds 50.00% to the mean L2 of the fit (1.000e-03 of the "
            "diagonal, 1.500e-03 quantised), over its 1% budget; the file keeps that error");
  plan.measures.linf_max = 1.1e-2;
  EXPECT_EQ(pack_budget_warning(plan),
            "--pack: quantisation at 24 bits, the most, adds 50.00% to the mean L2 of the fit (1.000e-03 of the "
            "diagonal, 1.500e-03 quantised), over its 1% budget, and 10.00% to the max Linf of the fit (1.000e-02 "
            "of the diagonal, 1.100e-02 quantised), over its 2% budget; the file keeps that error");
  plan.within_budget = true;
  EXPECT_EQ(pack_budget_warning(plan), "");
}

TEST(WriteVerifiedPack, AGoodFileIsWrittenAndMeasured) {
  const Encoded& e = encoded();
  const PackPlan plan = e.plan(0);
  const ScratchFile file("good");
  const PackVerification v = write_verified_pack(file.path, plan, e.frames);
  ASSERT_TRUE(fs::exists(file.path));
  EXPECT_EQ(fs::file_size(file.path), plan.bytes.size());
  // Decoded in float32: within the decoder's tolerance of what was measured.
  EXPECT_NEAR(v.l2_mean_decoded, plan.measures.l2_mean, 1e-6);
  EXPECT_NEAR(v.linf_max_decoded, plan.measures.linf_max, 1e-6);
  EXPECT_GE(v.verify_ms, v.unpack_ms);
}

TEST(WriteVerifiedPack, FramesReadByChunksGiveTheSameFileAndMeasures) {
  const Encoded& e = encoded();
  const PackPlan plan = e.plan(0);
  const ScratchFile whole_file("whole"), chunk_file("chunks");
  const PackVerification whole = write_verified_pack(whole_file.path, plan, e.frames);
  const std::string bytes = test::read_bytes(whole_file.path);
  for (const Index chunk : {Index{1}, Index{7}, Index{0}}) {
    const std::unique_ptr<FrameSource> source = sequence_frame_source(e.frames);
    const PackVerification v = write_verified_pack(chunk_file.path, plan, *source, chunk);
    EXPECT_EQ(std::memcmp(&v.l2_mean_decoded, &whole.l2_mean_decoded, sizeof(double)), 0) << chunk;
    EXPECT_EQ(std::memcmp(&v.linf_max_decoded, &whole.linf_max_decoded, sizeof(double)), 0) << chunk;
    EXPECT_TRUE(test::read_bytes(chunk_file.path) == bytes) << chunk;
  }
  // frames that are not the pack's: refused before anything is written
  fs::remove(chunk_file.path);
  Sequence fewer = e.frames;
  fewer.X = e.frames.X.leftCols(9);
  const std::unique_ptr<FrameSource> source = sequence_frame_source(fewer);
  EXPECT_THROW(write_verified_pack(chunk_file.path, plan, *source, 2), InvalidInputError);
  EXPECT_FALSE(fs::exists(chunk_file.path));
}

TEST(WriteVerifiedPack, ACorruptedFileIsRemoved) {
  const Encoded& e = encoded();
  PackPlan plan = e.plan(8);
  plan.bytes[plan.bytes.size() / 2] ^= 0x5A;  // a section's checksum no longer matches
  const ScratchFile file("corrupt");
  try {
    write_verified_pack(file.path, plan, e.frames);
    FAIL() << "a corrupted file was accepted";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("does not read back as written"), std::string::npos) << err.what();
  }
  EXPECT_FALSE(fs::exists(file.path));
}

TEST(WriteVerifiedPack, AFileThatIsNotThePlansArchiveIsRemoved) {
  const Encoded& e = encoded();
  PackPlan plan = e.plan(8);
  plan.archive.fps = 50.0;  // the bytes say 25
  const ScratchFile file("other");
  try {
    write_verified_pack(file.path, plan, e.frames);
    FAIL() << "a file of other parameters was accepted";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("parameters differ"), std::string::npos) << err.what();
  }
  EXPECT_FALSE(fs::exists(file.path));
}

TEST(WriteVerifiedPack, FramesTheFileDoesNotRebuildAreRefused) {
  const Encoded& e = encoded();
  const PackPlan plan = e.plan(8);
  Sequence other = e.frames;
  other.X.rightCols(3).array() += 0.5;  // the last frame is not what was encoded
  const ScratchFile file("frames");
  try {
    write_verified_pack(file.path, plan, other);
    FAIL() << "frames off by half a unit were accepted";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("decoded frames"), std::string::npos) << err.what();
  }
  EXPECT_FALSE(fs::exists(file.path));
}

}  // namespace
}  // namespace cager
