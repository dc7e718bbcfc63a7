// Animation transfer (CAGER section 6.4): a model placed inside the reference
// cage is encoded against that cage (its own coordinates) and driven by the
// cage animation. Through a `.cager` file, as `cager transfer` does it: the
// reference points themselves give back the decoded frames, and a
// midpoint-subdivided copy follows the true motion of its new points about as
// closely as the encoding follows the original ones.

#include <cager/codec/cager_file.hpp>
#include <cager/measures/measures.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"
#include "support/subdivision.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace cager {
namespace {

/// A smooth motion no cage reproduces exactly: a twist about z growing with
/// the frame, a bend, a stretch and a drift. Applied to any point set.
Eigen::MatrixXd analytic_motion(const Eigen::MatrixXd& P, Index frames) {
  Eigen::MatrixXd X(P.rows(), 3 * frames);
  for (Index t = 0; t < frames; ++t) {
    const double s = static_cast<double>(t) / static_cast<double>(frames - 1);
    for (Index i = 0; i < P.rows(); ++i) {
      const double x = P(i, 0), y = P(i, 1), z = P(i, 2);
      const double a = 0.6 * s * z;
      X(i, 3 * t + 0) = std::cos(a) * x - std::sin(a) * y + 0.25 * s * z * z + 0.1 * s;
      X(i, 3 * t + 1) = std::sin(a) * x + std::cos(a) * y;
      X(i, 3 * t + 2) = z * (1.0 + 0.15 * s * std::sin(2.0 * x));
    }
  }
  return X;
}

struct Scene {
  Mesh cage = test::box(0.8, 0.8, 1.3, 2, 2, 3);
  Mesh mesh = test::icosphere(2);
  Scene() { mesh.V = mesh.V * Eigen::Vector3d(0.6, 0.6, 1.1).asDiagonal(); }
};

/// Encodes `seq` and round-trips the result through a `.cager` file.
CagerArchive encode_and_pack(const Sequence& seq, const Scene& s, EncodeResult& result) {
  // A transfer carries the cages, not the corrections of the encoded points:
  // it is measured against the cages' own fit.
  EncodeOptions o;
  o.corrections.linf = 0.0;
  result = encode(seq, s.cage.V, s.cage.F, o);
  CagerArchive a;
  a.reference_points = seq.frame(0);
  a.reference_faces = s.mesh.F;
  a.cage_vertices = s.cage.V;
  a.cage_faces = s.cage.F;
  a.cages = result.cages;
  return unpack_cager(pack_cager(a, {.bits = 16}), "transfer");
}

TEST(Transfer, TheReferenceMeshItselfIsDecodedToRoundOff) {
  const Scene s;
  Sequence seq;
  seq.X = analytic_motion(s.mesh.V, 8);
  EncodeResult r;
  const CagerArchive a = encode_and_pack(seq, s, r);
  const Eigen::MatrixXd decoded = decode(a.reference_points, a.cage_vertices, a.cage_faces, a.cages);
  // The same points given as another model (a copy, reordered): each point's
  // trajectory is its decoded one.
  Eigen::MatrixXd other = a.reference_points.colwise().reverse();
  const Eigen::MatrixXd moved = decode(other, a.cage_vertices, a.cage_faces, a.cages);
  const double scale = seq.X.cwiseAbs().maxCoeff();
  EXPECT_LT((moved.colwise().reverse() - decoded).cwiseAbs().maxCoeff(), 1e-12 * scale);
  // And decoding the unpacked file rebuilds the encoder's reconstruction
  // within what 16-bit quantisation moves it.
  EXPECT_LT((decoded - r.W * r.cages).cwiseAbs().maxCoeff(), 1e-4 * scale);
}

TEST(Transfer, ASubdividedCopyFollowsTheTrueMotionAsCloselyAsTheEncoding) {
  const Scene s;
  const Index T = 10;
  Sequence seq;
  seq.X = analytic_motion(s.mesh.V, T);
  EncodeResult r;
  const CagerArchive a = encode_and_pack(seq, s, r);
  const test::MidpointSubdivision sub = test::midpoint_subdivision(s.mesh);
  const Index n = s.mesh.V.rows();
  ASSERT_EQ(sub.mesh.V.rows(), n + sub.edges.rows());
  ASSERT_EQ(sub.mesh.F.rows(), 4 * s.mesh.F.rows());
  ASSERT_GT(test::cage_winding_numbers(s.cage.V, s.cage.F, sub.mesh.V).minCoeff(), 0.99);

  const Eigen::MatrixXd moved = decode(sub.mesh.V, a.cage_vertices, a.cage_faces, a.cages);
  // The original points move exactly as decoded.
  const Eigen::MatrixXd decoded = decode(a.reference_points, a.cage_vertices, a.cage_faces, a.cages);
  EXPECT_LT((moved.topRows(n) - decoded).cwiseAbs().maxCoeff(), 1e-12 * seq.X.cwiseAbs().maxCoeff());

  // Against the motion applied to the subdivided points themselves.
  const Eigen::MatrixXd truth = analytic_motion(sub.mesh.V, T);
  const Eigen::MatrixXd Fs = compute_coordinates(a.cage_vertices, a.cage_faces, sub.mesh.V);
  const SequenceMeasures transfer = measure_sequence(Fs, a.cages, truth, a.cage_vertices, a.cage_faces, sub.mesh.V);
  const SequenceMeasures encoded = r.measures;
  ASSERT_GT(encoded.l2_mean, 1e-4);  // the motion is not one a cage reproduces exactly
  EXPECT_LT(transfer.l2_mean, 1.5 * encoded.l2_mean);
  EXPECT_GT(transfer.l2_mean, 0.5 * encoded.l2_mean);
  EXPECT_LT(transfer.linf_max, 1.5 * encoded.linf_max);

  // Only the midpoints, the points the encoding never saw: the same L2
  // measure (per-frame RMS over the diagonal, mean over frames).
  const Index e = sub.edges.rows();
  double midpoints_l2 = 0;
  for (Index t = 0; t < T; ++t) {
    const Eigen::MatrixXd d = moved.middleCols(3 * t, 3).bottomRows(e) - truth.middleCols(3 * t, 3).bottomRows(e);
    midpoints_l2 += std::sqrt(d.squaredNorm() / static_cast<double>(e)) / transfer.diagonal;
  }
  midpoints_l2 /= static_cast<double>(T);
  EXPECT_LT(midpoints_l2, 1.5 * encoded.l2_mean);
  EXPECT_GT(midpoints_l2, 0.5 * encoded.l2_mean);
}

TEST(Transfer, AModelDrivenByAKnownCageAnimationIsReproducedExactly) {
  // Frames generated from a known cage animation: the encoding recovers it,
  // so the subdivided copy follows its own cage-driven motion to round-off.
  const Scene s;
  const Eigen::MatrixXd cages = test::animate_cage(s.cage.V, 6, "bend");
  Sequence seq;
  seq.X = compute_coordinates(s.cage.V, s.cage.F, s.mesh.V) * cages;
  EncodeOptions plain;
  plain.inversion.regularization = Regularization::none;
  const EncodeResult r = encode(seq, s.cage.V, s.cage.F, plain);
  const test::MidpointSubdivision sub = test::midpoint_subdivision(s.mesh);
  const Eigen::MatrixXd moved = decode(sub.mesh.V, s.cage.V, s.cage.F, r.cages);
  const Eigen::MatrixXd truth = decode(sub.mesh.V, s.cage.V, s.cage.F, cages);
  EXPECT_LT((moved - truth).cwiseAbs().maxCoeff(), 1e-8 * cages.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace cager
