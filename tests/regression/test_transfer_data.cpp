// Animation transfer on real data (skipped when ../shared/data is absent):
// horse-gallop's reference mesh, subdivided 1-to-4 at its edge midpoints, is
// driven by the cage animation encoded from the original mesh. Its new points
// follow the subdivided animation (every midpoint halfway between its edge's
// endpoints in every frame) about as closely as the encoding follows the
// original points.

#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/measures/measures.hpp>
#include <cager/pipeline.hpp>

#include "support/shapes.hpp"
#include "support/subdivision.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

namespace {

using cager::Index;

TEST(TransferData, SubdividedHorseFollowsTheGallopAsCloselyAsTheEncoding) {
  const std::string dir = cager::test::shared_dataset("horse-gallop");
  if (dir.empty()) GTEST_SKIP() << "dataset horse-gallop not present";
  const cager::Mesh mesh = cager::read_obj(dir + "/reference.obj");
  const cager::Mesh cage = cager::read_obj(dir + "/cage.obj");
  const cager::Sequence seq = cager::read_pc2(dir + "/animation.pc2");
  // A transfer carries the cages, not the corrections of the encoded points:
  // it is measured against the cages' own fit.
  cager::EncodeOptions o;
  o.corrections.linf = 0.0;
  const cager::EncodeResult r = cager::encode(seq, cage.V, cage.F, o);

  const cager::test::MidpointSubdivision sub = cager::test::midpoint_subdivision(mesh);
  const Index n = mesh.V.rows();
  // The subdivided animation: each midpoint halfway along its edge.
  Eigen::MatrixXd truth(sub.mesh.V.rows(), seq.X.cols());
  truth.topRows(n) = seq.X;
  for (Index e = 0; e < sub.edges.rows(); ++e)
    truth.row(n + e) = 0.5 * (seq.X.row(sub.edges(e, 0)) + seq.X.row(sub.edges(e, 1)));

  // Transfer is for models placed inside the cage: keep the midpoints it encloses.
  const Eigen::VectorXd w = cager::test::cage_winding_numbers(cage.V, cage.F, sub.mesh.V.bottomRows(sub.edges.rows()));
  std::vector<Index> inside;
  for (Index e = 0; e < w.size(); ++e)
    if (w(e) > 0.5) inside.push_back(n + e);
  ASSERT_GT(static_cast<double>(inside.size()), 0.95 * static_cast<double>(w.size()));
  Eigen::MatrixXd P(static_cast<Index>(inside.size()), 3), X(P.rows(), truth.cols());
  for (Index k = 0; k < P.rows(); ++k) {
    P.row(k) = sub.mesh.V.row(inside[static_cast<std::size_t>(k)]);
    X.row(k) = truth.row(inside[static_cast<std::size_t>(k)]);
  }

  const Eigen::MatrixXd Fs = cager::compute_coordinates(cage.V, cage.F, P);
  const cager::SequenceMeasures m = cager::measure_sequence(Fs, r.cages, X, cage.V, cage.F, P);
  // In units of the mesh's diagonal, as the encoding's measures are.
  const cager::SequenceMeasures& encoded = r.measures;
  const double unit = m.diagonal / encoded.diagonal;
  const double l2_mean = m.l2_mean * unit, linf_max = m.linf_max * unit;
  EXPECT_LT(l2_mean, 1.5 * encoded.l2_mean);
  EXPECT_GT(l2_mean, 0.5 * encoded.l2_mean);
  EXPECT_LT(linf_max, 1.5 * encoded.linf_max);
  std::printf("horse-gallop: encode L2 mean %.4g, Linf max %.4g; %zu of %td midpoints inside the cage: L2 mean %.4g, Linf max %.4g\n",
              encoded.l2_mean, encoded.linf_max, inside.size(), w.size(), l2_mean, linf_max);
}

}  // namespace
