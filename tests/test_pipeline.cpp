#include <cager/demo.hpp>
#include <cager/errors.hpp>
#include <cager/coordinates/green.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <vector>
#include <gtest/gtest.h>
#include <omp.h>

namespace {

using cager::Index;

// A sequence generated from a known cage animation through the cage's own
// coordinates: inversion must give that cage animation back.
struct Generated {
  cager::Mesh cage = cager::test::box(1.0, 1.0, 1.5, 2, 2, 3);
  Eigen::MatrixXd P_R = cager::test::random_points(600, -0.9, 0.9, 21);
  Eigen::MatrixXd cages;
  cager::Sequence seq;
  explicit Generated(const std::string& kind, Index T = 6) {
    P_R.col(2) *= 1.5;
    const Eigen::MatrixXd W = cager::compute_coordinates(cage.V, cage.F, P_R);
    cages = cager::test::animate_cage(cage.V, T, kind);
    seq.X = W * cages;
  }
};

cager::EncodeOptions plain(cager::Solver solver) {
  cager::EncodeOptions o;
  o.solver = solver;
  o.inversion.regularization = cager::Regularization::none;
  return o;
}

class ExactRecovery : public ::testing::TestWithParam<std::string> {};

TEST_P(ExactRecovery, MaxVolAndLeastSquaresRecoverTheGeneratingCages) {
  Generated g(GetParam());
  for (cager::Solver solver : {cager::Solver::maxvol, cager::Solver::lsq}) {
    const cager::EncodeResult r = cager::encode(g.seq, g.cage.V, g.cage.F, plain(solver));
    const double scale = g.cages.cwiseAbs().maxCoeff();
    EXPECT_LT((r.cages - g.cages).cwiseAbs().maxCoeff(), 1e-8 * scale) << cager::to_string(solver);
    EXPECT_LT(r.measures.l2_max, 1e-10);
  }
}

INSTANTIATE_TEST_SUITE_P(Motions, ExactRecovery,
                         ::testing::Values("rigid", "affine", "twist", "bend", "stretch", "random"));

TEST(Pipeline, ReferencePoseIsReproduced) {
  Generated g("twist");
  const cager::EncodeResult r = cager::encode(g.seq, g.cage.V, g.cage.F, plain(cager::Solver::maxvol));
  EXPECT_LT(r.reference_residual, 1e-12);
  EXPECT_TRUE(r.selection.converged);
  EXPECT_EQ(r.rows.size(), g.cage.V.rows());
  EXPECT_GT(r.conditioning.cond_W, r.conditioning.cond_WH);  // MaxVol improves conditioning
}

TEST(Pipeline, UserWeightsReplaceTheCoordinates) {
  Generated g("bend");
  cager::EncodeOptions o = plain(cager::Solver::maxvol);
  const cager::EncodeResult a = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  o.weights = a.W;
  const cager::EncodeResult b = cager::encode(g.seq, g.cage.V, g.cage.F, o);
  EXPECT_EQ(a.cages, b.cages);
  o.weights = a.W.leftCols(a.W.cols() - 1);
  EXPECT_THROW(cager::encode(g.seq, g.cage.V, g.cage.F, o), cager::InvalidInputError);
}

TEST(Pipeline, DecodeRebuildsTheEncodedReconstruction) {
  Generated g("affine");
  const cager::EncodeResult r = cager::encode(g.seq, g.cage.V, g.cage.F, {});
  const Eigen::MatrixXd Q = cager::decode(g.P_R, g.cage.V, g.cage.F, r.cages);
  EXPECT_LT((Q - r.W * r.cages).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Pipeline, DecodeGreenFromCageVerticesIsTheGreenDeformation) {
  // Vertex positions only: the face vectors come from each deformed cage
  // (normal times stretch), so the reference cage gives the reference points
  // and a similarity of the cage the same similarity of the points.
  const Generated g("rigid");
  const cager::CoordinatesOptions green{.system = cager::CoordinateSystem::green};
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, 1.0, -0.4).normalized()).matrix();
  const double s = 1.7;
  const Eigen::RowVector3d shift(-2.0, 0.5, 3.0);
  Eigen::MatrixXd cages(g.cage.V.rows(), 6);
  cages << g.cage.V, (s * g.cage.V * R.transpose()).rowwise() + shift;
  const Eigen::MatrixXd Q = cager::decode(g.P_R, g.cage.V, g.cage.F, cages, green);
  ASSERT_EQ(Q.rows(), g.P_R.rows());
  ASSERT_EQ(Q.cols(), 6);
  const double diag = cager::bounding_box_diagonal(g.P_R);
  EXPECT_LT((Q.leftCols(3) - g.P_R).rowwise().norm().maxCoeff() / diag, 1e-12);
  const Eigen::MatrixXd expected = (s * g.P_R * R.transpose()).rowwise() + shift;
  EXPECT_LT((Q.rightCols(3) - expected).rowwise().norm().maxCoeff() / (s * diag), 1e-12);
  // The full unknowns (as encode writes them) still decode as they are.
  const Eigen::MatrixXd U = cager::cage_unknowns(cager::CoordinateSystem::green, g.cage.V, g.cage.F);
  EXPECT_LT((cager::decode(g.P_R, g.cage.V, g.cage.F, U, green) - g.P_R).cwiseAbs().maxCoeff(), 1e-12 * diag);
  // Neither #V nor #V + #T rows: rejected.
  EXPECT_THROW(cager::decode(g.P_R, g.cage.V, g.cage.F, cages.topRows(5), green), cager::InvalidInputError);
}

TEST(Pipeline, DefaultSpectralSettingFitsTheDemoAndKeepsCagesSmooth) {
  const cager::DemoScene d = cager::make_demo_scene({.frames = 24, .resolution = 24});
  const cager::EncodeResult spectral = cager::encode(d.sequence, d.cage.V, d.cage.F, {});
  EXPECT_EQ(spectral.inverse.regularized_directions, 20);
  EXPECT_LT(spectral.measures.l2_mean, 1e-2);
  const cager::EncodeResult none = cager::encode(d.sequence, d.cage.V, d.cage.F, plain(cager::Solver::maxvol));
  EXPECT_LE(none.measures.l2_mean, spectral.measures.l2_mean + 1e-12);
}

TEST(Pipeline, RejectsBadInput) {
  Generated g("rigid");
  cager::EncodeOptions o;
  o.reference_frame = 99;
  EXPECT_THROW(cager::encode(g.seq, g.cage.V, g.cage.F, o), cager::InvalidInputError);
  cager::Sequence nan = g.seq;
  nan.X(3, 4) = std::nan("");
  EXPECT_THROW(cager::encode(nan, g.cage.V, g.cage.F, {}), cager::InvalidInputError);
  cager::Mesh open = g.cage;
  open.F.conservativeResize(open.F.rows() - 1, 3);
  EXPECT_THROW(cager::encode(g.seq, open.V, open.F, {}), cager::InvalidInputError);
  EXPECT_THROW(cager::parse_solver("qr"), cager::InvalidInputError);
}

// The conditioning's spectrum of W through W_H runs on a thread of its own
// beside the factorisation when more than one thread is allowed, on the
// caller's otherwise: the same bits either way, and conditioning()'s.
TEST(Pipeline, TheSpectrumTakenBesideTheFactorisationIsTheSameWhateverTheThreads) {
  Generated g("bend");
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const cager::EncodeResult one = cager::encode(g.seq, g.cage.V, g.cage.F, {});
  omp_set_num_threads(3);
  const cager::EncodeResult three = cager::encode(g.seq, g.cage.V, g.cage.F, {});
  omp_set_num_threads(saved);
  ASSERT_EQ(one.conditioning.sv_W.size(), g.cage.V.rows());
  EXPECT_EQ(one.conditioning.sv_W, three.conditioning.sv_W);
  EXPECT_EQ(one.conditioning.cond_W, three.conditioning.cond_W);
  EXPECT_EQ(one.cages, three.cages);
  const Eigen::VectorXd direct = cager::conditioning(one.W, one.rows).sv_W;
  EXPECT_LT(((one.conditioning.sv_W - direct).array() / direct.array()).abs().maxCoeff(), 1e-10);
  // Encodes on a caller's own threads (the spectrum then on each caller's).
  std::vector<cager::EncodeResult> inside(2);
#pragma omp parallel for num_threads(2)
  for (int k = 0; k < 2; ++k) inside[static_cast<std::size_t>(k)] = cager::encode(g.seq, g.cage.V, g.cage.F, {});
  for (const cager::EncodeResult& r : inside) {
    EXPECT_EQ(r.conditioning.sv_W, one.conditioning.sv_W);
    EXPECT_EQ(r.cages, one.cages);
  }
}

TEST(Pipeline, ProgressCanCancel) {
  Generated g("rigid");
  cager::EncodeOptions o;
  o.progress = [](std::string_view, double) { return false; };
  EXPECT_THROW(cager::encode(g.seq, g.cage.V, g.cage.F, o), cager::Cancelled);
}

}  // namespace

namespace {

// Small cages (m <= 20 = the default spectrum): the default encode (spectral,
// s = 20, lambda = 1) must fit the data, not return the term's minimiser.
class SmallCageDefaults : public ::testing::TestWithParam<std::string> {};

TEST_P(SmallCageDefaults, DefaultEncodeRecoversTheGeneratingCages) {
  const cager::Mesh cage = GetParam() == "cube" ? cager::test::cube() : cager::test::icosphere(0);
  const Eigen::MatrixXd P_R = cager::test::random_points_in_ball(400, 0.5, 31);
  const Eigen::MatrixXd W = cager::compute_coordinates(cage.V, cage.F, P_R);
  const Eigen::MatrixXd cages = cager::test::animate_cage(cage.V, 5, "affine");
  cager::Sequence seq;
  seq.X = W * cages;
  for (cager::Solver solver : {cager::Solver::maxvol, cager::Solver::lsq}) {
    cager::EncodeOptions o;  // the defaults
    o.solver = solver;
    const cager::EncodeResult r = cager::encode(seq, cage.V, cage.F, o);
    EXPECT_EQ(r.inverse.regularized_directions, 0);
    EXPECT_LT((r.cages - cages).cwiseAbs().maxCoeff(), 1e-8 * cages.cwiseAbs().maxCoeff());
    EXPECT_LT(r.measures.l2_max, 1e-10);
    EXPECT_TRUE(std::isfinite(r.measures.edge_stretch_max));
  }
}

INSTANTIATE_TEST_SUITE_P(Cages, SmallCageDefaults, ::testing::Values("cube", "icosahedron"));

}  // namespace

namespace {

bool mentions(const std::vector<cager::QualityWarning>& warnings, const std::string& word) {
  for (const auto& w : warnings)
    if (w.text.find(word) != std::string::npos) return true;
  return false;
}

TEST(Quality, EnclosureOfTheReferencePoints) {
  Generated g("twist");
  const cager::EncodeResult r = cager::encode(g.seq, g.cage.V, g.cage.F, {});
  EXPECT_EQ(r.enclosure.outside, 0);
  EXPECT_EQ(r.enclosure.winding.size(), g.P_R.rows());
  EXPECT_FALSE(mentions(cager::quality_warnings(r), "outside"));
  // The same points against a cage shrunk by 0.8: some are outside.
  const Eigen::MatrixXd small = 0.8 * g.cage.V;
  const cager::EncodeResult s = cager::encode(g.seq, small, g.cage.F, {});
  Index expected = 0;
  for (Index i = 0; i < g.P_R.rows(); ++i)
    expected += (g.P_R.row(i).array().abs() > Eigen::Array3d(0.8, 0.8, 1.2).transpose()).any();
  EXPECT_EQ(s.enclosure.outside, expected);
  EXPECT_GT(expected, 0);
  EXPECT_TRUE(mentions(cager::quality_warnings(s), "outside"));
  EXPECT_FALSE(mentions(cager::quality_warnings(s, {.points_outside = expected}), "outside"));
}

TEST(Quality, ConditioningAndJitterWarnExactlyAboveTheirThresholds) {
  Generated g("bend", 8);
  const cager::EncodeResult r = cager::encode(g.seq, g.cage.V, g.cage.F, {});
  ASSERT_GT(r.measures.jitter_ratio, 0);
  EXPECT_TRUE(cager::quality_warnings(r).empty());  // a well-posed synthetic case
  const double c = r.conditioning.cond_W, j = r.measures.jitter_ratio;
  EXPECT_TRUE(mentions(cager::quality_warnings(r, {.cond_W = 0.99 * c}), "cond(F)"));
  EXPECT_FALSE(mentions(cager::quality_warnings(r, {.cond_W = 1.01 * c}), "cond(F)"));
  EXPECT_TRUE(mentions(cager::quality_warnings(r, {.jitter_ratio = 0.99 * j}), "jitter"));
  EXPECT_FALSE(mentions(cager::quality_warnings(r, {.jitter_ratio = 1.01 * j}), "jitter"));
}

TEST(Quality, GreenVertexOnlyDecodeIsMeasuredAndWarned) {
  cager::EncodeOptions o = plain(cager::Solver::maxvol);
  o.coordinates.system = cager::CoordinateSystem::green;
  // A similarity of the cage: the Green deformation is exact, vertices suffice.
  {
    Generated g("rigid");
    const Eigen::MatrixXd W = cager::compute_coordinates(g.cage.V, g.cage.F, g.P_R, o.coordinates);
    g.seq.X = W * cager::green_unknowns(g.cage.V, g.cage.F, g.cages);
    const cager::EncodeResult r = cager::encode(g.seq, g.cage.V, g.cage.F, o);
    ASSERT_TRUE(r.green_vertex_only.has_value());
    EXPECT_LT(r.green_vertex_only->linf_max, 1e-8);
    EXPECT_FALSE(mentions(cager::quality_warnings(r), "Green"));
  }
  // Points moved by MVC of a twisted cage: the free face vectors fit them,
  // the vertices alone through the Green deformation do not.
  {
    Generated g("twist");
    const cager::EncodeResult r = cager::encode(g.seq, g.cage.V, g.cage.F, o);
    ASSERT_TRUE(r.green_vertex_only.has_value());
    const Eigen::MatrixXd Q = cager::decode(g.P_R, g.cage.V, g.cage.F, r.cages.topRows(g.cage.V.rows()),
                                            o.coordinates);
    double linf = 0;
    for (Index t = 0; t < g.seq.frames(); ++t)
      linf = std::max(linf, (Q.middleCols(3 * t, 3) - g.seq.frame(t)).rowwise().norm().maxCoeff());
    EXPECT_NEAR(r.green_vertex_only->linf_max, linf / cager::bounding_box_diagonal(g.P_R), 1e-12);
    EXPECT_GT(r.green_vertex_only->linf_max, 2.0 * r.measures.linf_max);
    EXPECT_TRUE(mentions(cager::quality_warnings(r), "Green"));
  }
  // MVC: nothing to compare.
  Generated g("twist");
  EXPECT_FALSE(cager::encode(g.seq, g.cage.V, g.cage.F, {}).green_vertex_only.has_value());
}

}  // namespace
