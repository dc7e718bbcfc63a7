#include <cager/codec/cager_file.hpp>
#include <cager/errors.hpp>
#include <cager/io/obj.hpp>

#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <random>

namespace cager {
namespace {

/// A mesh of double-precision points (not float32-representable), its cage
/// and a twisting cage animation.
CagerArchive make_archive(Index frames = 12, CoordinateSystem system = CoordinateSystem::mvc) {
  CagerArchive a;
  const Mesh sphere = test::icosphere(2);
  a.reference_points = 0.7 * sphere.V + 0.01 * test::random_points(sphere.V.rows(), -1, 1, 3);
  a.reference_faces = sphere.F;
  const Mesh cage = test::icosphere(1);
  a.cage_vertices = 1.3 * cage.V;
  a.cage_faces = cage.F;
  a.coordinates.system = system;
  a.coordinates.harmonic.resolution = 48;
  a.reference_frame = frames / 2;
  a.cages = test::animate_cage(a.cage_vertices, frames, "twist");
  a.fps = 30.0;
  a.start_frame = 5.0;
  return a;
}

bool bit_equal(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return A.rows() == B.rows() && A.cols() == B.cols() &&
         std::memcmp(A.data(), B.data(), sizeof(double) * static_cast<std::size_t>(A.size())) == 0;
}

void expect_same_mesh_and_metadata(const CagerArchive& a, const CagerArchive& b) {
  EXPECT_TRUE(bit_equal(a.reference_points, b.reference_points));
  EXPECT_EQ(a.reference_faces, b.reference_faces);
  EXPECT_TRUE(bit_equal(a.cage_vertices, b.cage_vertices));
  EXPECT_EQ(a.cage_faces, b.cage_faces);
  EXPECT_EQ(a.coordinates.system, b.coordinates.system);
  EXPECT_EQ(a.coordinates.harmonic.resolution, b.coordinates.harmonic.resolution);
  EXPECT_EQ(a.reference_frame, b.reference_frame);
  EXPECT_EQ(a.fps, b.fps);
  EXPECT_EQ(a.start_frame, b.start_frame);
}

/// Largest per-coordinate quantisation error allowed: half a step plus the
/// round-off of lo + q * step.
double tolerance(double step, const Eigen::MatrixXd& cages) {
  return 0.5 * step + 1e-14 * (1.0 + cages.cwiseAbs().maxCoeff());
}

TEST(CagerFile, PackThenUnpackIsExactForTheMeshAndWithinHalfAStepForTheCages) {
  const CagerArchive a = make_archive();
  const std::string bytes = pack_cager(a);
  const CagerArchive b = unpack_cager(bytes, "memory");
  expect_same_mesh_and_metadata(a, b);
  ASSERT_EQ(b.cages.rows(), a.cages.rows());
  ASSERT_EQ(b.cages.cols(), a.cages.cols());
  const CagerInfo info = describe_cager(bytes, "memory");
  EXPECT_EQ(info.bits, PackOptions{}.bits);
  EXPECT_GT(info.vertex_step, 0.0);
  EXPECT_LE((b.cages - a.cages).cwiseAbs().maxCoeff(), tolerance(info.vertex_step, a.cages));
  // the error is a quantisation error, not zero: the test can fail
  EXPECT_GT((b.cages - a.cages).cwiseAbs().maxCoeff(), 0.1 * info.vertex_step);
}

TEST(CagerFile, StepCoversTheLargestAxisRangeInTwoToTheBitsMinusOneSteps) {
  const CagerArchive a = make_archive();
  for (int bits : {4, 8, 12, 16, 24}) {
    const std::string bytes = pack_cager(a, {.bits = bits});
    const CagerInfo info = describe_cager(bytes, "memory");
    double range = 0;
    for (int k = 0; k < 3; ++k) {
      Eigen::VectorXd axis(a.cages.rows() * (a.cages.cols() / 3));
      for (Index t = 0; t < a.cages.cols() / 3; ++t)
        axis.segment(t * a.cages.rows(), a.cages.rows()) = a.cages.col(3 * t + k);
      range = std::max(range, axis.maxCoeff() - axis.minCoeff());
    }
    EXPECT_NEAR(info.vertex_step, range / (std::ldexp(1.0, bits) - 1), 1e-15 * range) << bits;
    const CagerArchive b = unpack_cager(bytes, "memory");
    EXPECT_LE((b.cages - a.cages).cwiseAbs().maxCoeff(), tolerance(info.vertex_step, a.cages)) << bits;
  }
}

TEST(CagerFile, QuantisedCagesAreExactlyWhatTheDecoderReproduces) {
  for (CoordinateSystem system : {CoordinateSystem::mvc, CoordinateSystem::green}) {
    CagerArchive a = make_archive(9, system);
    if (system == CoordinateSystem::green) {
      // vertices then one unit vector per face, all frames
      Eigen::MatrixXd normals = Eigen::MatrixXd::Random(a.cage_faces.rows(), a.cages.cols());
      Eigen::MatrixXd cages(a.cages.rows() + normals.rows(), a.cages.cols());
      cages << a.cages, normals;
      a.cages = cages;
    }
    const CagerArchive b = unpack_cager(pack_cager(a, {.bits = 10}), "memory");
    EXPECT_TRUE(bit_equal(b.cages, quantised_cages(a.cages, a.cage_vertices.rows(), 10)));
  }
}

TEST(CagerFile, LevelsBetweenPowersOfTwoSetTheStepAndShrinkTheStream) {
  const CagerArchive a = make_archive(30);
  const CagerInfo full = describe_cager(pack_cager(a, {.bits = 10}), "memory");
  std::size_t previous = 0;
  for (std::int64_t levels : {1023, 800, 600}) {
    const std::string bytes = pack_cager(a, {.bits = 10, .levels = levels});
    const CagerInfo info = describe_cager(bytes, "memory");
    EXPECT_NEAR(info.vertex_step, full.vertex_step * 1023.0 / static_cast<double>(levels), 1e-12) << levels;
    const CagerArchive b = unpack_cager(bytes, "memory");
    EXPECT_TRUE(bit_equal(b.cages, quantised_cages(a.cages, a.cage_vertices.rows(), 10, levels))) << levels;
    EXPECT_LE((b.cages - a.cages).cwiseAbs().maxCoeff(), tolerance(info.vertex_step, a.cages)) << levels;
    const auto frames = std::find_if(info.sections.begin(), info.sections.end(),
                                     [](const CagerSectionInfo& s) { return s.tag == "FRAM"; });
    ASSERT_NE(frames, info.sections.end());
    if (previous > 0) {
      EXPECT_LT(frames->size, previous) << levels;
    }
    previous = frames->size;
  }
  EXPECT_THROW(pack_cager(a, {.bits = 10, .levels = 1024}), InvalidInputError);
  EXPECT_THROW(pack_cager(a, {.bits = 10, .levels = -1}), InvalidInputError);
  EXPECT_THROW(quantised_cages(a.cages, a.cage_vertices.rows(), 10, 4096), InvalidInputError);
}

TEST(CagerFile, RowsOfLessInfluenceGetCoarserStepsByPowersOfTwo) {
  // Fitted cages jitter: residuals of many levels, which coarser rows shrink.
  CagerArchive a = make_archive(60);
  a.cages += 0.01 * test::random_points(a.cages.rows(), -1, 1, 9).replicate(1, a.cages.cols() / 3).cwiseProduct(
                        Eigen::MatrixXd::Random(a.cages.rows(), a.cages.cols()));
  const Index m = a.cages.rows();
  // Influence 1 for even rows, 1/8 for odd ones (shift 3), 0 for row 1 (the largest shift, 16).
  Eigen::VectorXd influence(m);
  for (Index j = 0; j < m; ++j) influence(j) = j % 2 == 0 ? 1.0 : 0.125;
  influence(1) = 0.0;
  const PackOptions uniform{.bits = 12};
  const PackOptions weighted{.bits = 12, .influence = influence};
  const std::string plain_bytes = pack_cager(a, uniform), bytes = pack_cager(a, weighted);
  const CagerInfo info = describe_cager(bytes, "memory");
  EXPECT_NE(info.predictor.find("row steps"), std::string::npos);
  EXPECT_EQ(describe_cager(plain_bytes, "memory").predictor.find("row steps"), std::string::npos);
  EXPECT_EQ(info.version_major, 1);
  EXPECT_EQ(info.version_minor, 1);
  const CagerArchive b = unpack_cager(bytes, "memory");
  expect_same_mesh_and_metadata(a, b);
  EXPECT_TRUE(bit_equal(b.cages, quantised_cages(a.cages, a.cage_vertices.rows(), weighted)));
  double coarse_error = 0;
  for (Index j = 0; j < m; ++j) {
    const int shift = j == 1 ? 16 : (j % 2 == 0 ? 0 : 3);
    const double step = std::ldexp(info.vertex_step, shift);
    const double error = (b.cages.row(j) - a.cages.row(j)).cwiseAbs().maxCoeff();
    EXPECT_LE(error, tolerance(step, a.cages)) << j;
    if (shift == 3) coarse_error = std::max(coarse_error, error);
  }
  // The odd rows really are coarser (the test can fail), and the stream is smaller.
  EXPECT_GT(coarse_error, 0.6 * info.vertex_step);
  auto frames_size = [](const std::string& file) {
    for (const CagerSectionInfo& s : describe_cager(file, "memory").sections)
      if (s.tag == "FRAM") return s.size;
    return std::uint64_t{0};
  };
  EXPECT_LT(frames_size(bytes), frames_size(plain_bytes));
  // Uniform influence is no row steps at all: the same bytes as without.
  EXPECT_EQ(pack_cager(a, {.bits = 12, .influence = Eigen::VectorXd::Constant(m, 2.0)}), plain_bytes);
  EXPECT_THROW(pack_cager(a, {.influence = Eigen::VectorXd::Ones(m - 1)}), InvalidInputError);
  EXPECT_THROW(pack_cager(a, {.influence = -Eigen::VectorXd::Ones(m)}), InvalidInputError);
}

TEST(CagerFile, GreenFaceVectorsAreAQuantisationBlockOfTheirOwn) {
  CagerArchive a = make_archive(8, CoordinateSystem::green);
  Eigen::MatrixXd normals = 1e-3 * Eigen::MatrixXd::Random(a.cage_faces.rows(), a.cages.cols());
  Eigen::MatrixXd cages(a.cages.rows() + normals.rows(), a.cages.cols());
  cages << a.cages, normals;
  a.cages = cages;
  const std::string bytes = pack_cager(a);
  const CagerInfo info = describe_cager(bytes, "memory");
  EXPECT_EQ(info.unknowns, a.cage_vertices.rows() + a.cage_faces.rows());
  // the tiny face vectors get a step of their own, not the vertices' step
  EXPECT_LT(info.face_vector_step, 0.01 * info.vertex_step);
  const CagerArchive b = unpack_cager(bytes, "memory");
  const Index nv = a.cage_vertices.rows();
  EXPECT_LE((b.cages.topRows(nv) - a.cages.topRows(nv)).cwiseAbs().maxCoeff(),
            tolerance(info.vertex_step, a.cages));
  EXPECT_LE((b.cages.bottomRows(normals.rows()) - normals).cwiseAbs().maxCoeff(),
            tolerance(info.face_vector_step, normals));
  // Green cages may also be stored without their face vectors
  a.cages = a.cages.topRows(nv).eval();
  EXPECT_EQ(unpack_cager(pack_cager(a), "memory").cages.rows(), nv);
}

TEST(CagerFile, Float32PointsAreStoredAsFloat32AndStillBitExact) {
  CagerArchive a = make_archive();
  a.reference_points = a.reference_points.cast<float>().cast<double>();
  const std::string single = pack_cager(a);
  EXPECT_EQ(describe_cager(single, "memory").point_precision_bytes, 4);
  expect_same_mesh_and_metadata(a, unpack_cager(single, "memory"));
  // one value that is not a float32 forces float64 for all
  a.reference_points(3, 1) += 1e-12;
  const std::string dbl = pack_cager(a);
  EXPECT_EQ(describe_cager(dbl, "memory").point_precision_bytes, 8);
  expect_same_mesh_and_metadata(a, unpack_cager(dbl, "memory"));
  // float32 values printed as text and read back as doubles stay 4 bytes
  for (int digits : {9, 6}) {
    a.reference_points = make_archive().reference_points.cast<float>().cast<double>();
    for (Index i = 0; i < a.reference_points.size(); ++i) {
      char text[64];
      std::snprintf(text, sizeof text, "%.*g", digits, a.reference_points.data()[i]);
      a.reference_points.data()[i] = std::strtod(text, nullptr);
    }
    const std::string printed = pack_cager(a);
    const CagerInfo info = describe_cager(printed, "memory");
    EXPECT_EQ(info.point_precision_bytes, 4) << digits;
    EXPECT_GE(info.point_decimal_digits, digits);  // more digits print the same value
    expect_same_mesh_and_metadata(a, unpack_cager(printed, "memory"));
  }
  // negative zero keeps its sign bit
  a.reference_points(0, 0) = -0.0;
  expect_same_mesh_and_metadata(a, unpack_cager(pack_cager(a), "memory"));
}

TEST(CagerFile, PrintedPointsOnAMeshAreCodedAsDecimalRanksBitExactly) {
  // A finely tessellated sphere printed with 6 digits, as OBJ exports are:
  // values of both signs, zeros, and every decade from 1e-7 to 100.
  CagerArchive a = make_archive();
  const Mesh sphere = test::icosphere(4);
  a.reference_faces = sphere.F;
  a.reference_points = 50.0 * sphere.V;
  a.reference_points.row(0).setZero();
  a.reference_points(1, 0) = 3.7e-7;
  a.reference_points(2, 1) = -0.00123;
  for (Index i = 0; i < a.reference_points.size(); ++i) {
    char text[64];
    std::snprintf(text, sizeof text, "%.6g", static_cast<double>(static_cast<float>(a.reference_points.data()[i])));
    a.reference_points.data()[i] = std::strtod(text, nullptr);
  }
  const std::string bytes = pack_cager(a);
  const CagerInfo info = describe_cager(bytes, "memory");
  EXPECT_EQ(info.point_codec, "decimal ranks");
  EXPECT_EQ(info.point_decimal_digits, 6);
  expect_same_mesh_and_metadata(a, unpack_cager(bytes, "memory"));
  // Far smaller than the float32 bits would be (12 bytes a point raw).
  const auto pnts = std::find_if(info.sections.begin(), info.sections.end(),
                                 [](const CagerSectionInfo& s) { return s.tag == "PNTS"; });
  ASSERT_NE(pnts, info.sections.end());
  EXPECT_LT(static_cast<double>(pnts->size), 6.0 * static_cast<double>(a.reference_points.rows()));
  // float32 data rounded from such text (the float32 nearest each decimal):
  // still decimal ranks, decoded to the same float32 values.
  CagerArchive f = a;
  f.reference_points = a.reference_points.cast<float>().cast<double>();
  const std::string floats = pack_cager(f);
  EXPECT_EQ(describe_cager(floats, "memory").point_codec, "decimal ranks");
  EXPECT_EQ(describe_cager(floats, "memory").point_decimal_digits, 0);
  expect_same_mesh_and_metadata(f, unpack_cager(floats, "memory"));
  // -0 has no rank: the meshopt codec keeps its sign bit.
  a.reference_points(0, 0) = -0.0;
  const std::string signed_zero = pack_cager(a);
  EXPECT_EQ(describe_cager(signed_zero, "memory").point_codec, "meshopt");
  expect_same_mesh_and_metadata(a, unpack_cager(signed_zero, "memory"));
}

/// A random mesh of the kinds the OBJ reader accepts: repeated-vertex and
/// fully degenerate triangles, unreferenced vertices, duplicate positions,
/// several components, a single triangle; values printed as text with 6 or 9
/// digits, float32 or float64, with zeros and a wide spread of magnitudes.
CagerArchive random_mesh_archive(std::mt19937& rng) {
  CagerArchive a = make_archive(2);
  auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  const Index n = pick(0, 3) == 0 ? 3 : pick(3, 60);
  Eigen::MatrixXd V(n, 3);
  const int kind = pick(0, 3);  // 0: 6 digits, 1: 9 digits, 2: float32, 3: float64
  const double scale = std::pow(10.0, pick(0, 4) == 0 ? pick(-44, 30) : pick(-8, 6));  // float32 subnormals too
  for (Index i = 0; i < V.size(); ++i) {
    double v = scale * std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
    if (pick(0, 9) == 0) v = 0.0;
    if (pick(0, 19) == 0) v *= 1e4;
    V.data()[i] = v;
  }
  for (Index i = 0; i < n; ++i)
    if (pick(0, 6) == 0) V.row(i) = V.row(pick(0, static_cast<int>(n) - 1));  // duplicate position
  for (Index i = 0; i < V.size(); ++i) {
    double& v = V.data()[i];
    if (kind == 3) continue;
    v = static_cast<double>(static_cast<float>(v));
    if (kind < 2) {
      char text[64];
      std::snprintf(text, sizeof text, "%.*g", kind == 0 ? 6 : 9, v);
      v = std::strtod(text, nullptr);
    }
  }
  const Index faces = n == 3 ? 1 : pick(1, 3 * static_cast<int>(n));
  // Faces use the first `used` vertices, in up to three disjoint components;
  // the rest are unreferenced.
  const int used = std::max(3, static_cast<int>(n) - pick(0, 5));
  const int components = std::min(pick(1, 3), used / 3);
  Eigen::MatrixXi F(faces, 3);
  for (Index f = 0; f < faces; ++f) {
    const int c = pick(0, components - 1);
    const int lo = c * used / components, hi = (c + 1) * used / components - 1;
    for (int k = 0; k < 3; ++k) F(f, k) = pick(lo, hi);
    const int degenerate = pick(0, 5);
    if (degenerate == 0) F(f, 1) = F(f, 0);                  // f i i j
    if (degenerate == 1) F(f, 2) = F(f, 1) = F(f, 0);        // f i i i
    if (degenerate == 2) F(f, 0) = F(f, 2);                  // f j i j
  }
  if (n == 3) F << 0, 1, 2;
  a.reference_points = V;
  a.reference_faces = F;
  return a;
}

TEST(CagerFile, EveryMeshTheObjReaderAcceptsRoundTripsBitExactly) {
  std::mt19937 rng(11);
  int decimal = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const CagerArchive a = random_mesh_archive(rng);
    const std::string bytes = pack_cager(a);
    CagerArchive b;
    ASSERT_NO_THROW(b = unpack_cager(bytes, "memory")) << "trial " << trial;
    ASSERT_TRUE(bit_equal(a.reference_points, b.reference_points)) << "trial " << trial;
    ASSERT_EQ(a.reference_faces, b.reference_faces) << "trial " << trial;
    decimal += describe_cager(bytes, "memory").point_codec == "decimal ranks";
  }
  EXPECT_GT(decimal, 50);  // the neighbour-predicted codec is exercised
}

TEST(CagerFile, ARepeatedVertexTriangleDoesNotCorruptPredictedPoints) {
  // `f 1 1 2`: point 0 is its own mesh neighbour; it must not predict itself.
  CagerArchive a = make_archive(2);
  const Mesh sphere = test::icosphere(3);
  a.reference_points = sphere.V;
  for (Index i = 0; i < a.reference_points.size(); ++i) {
    char text[64];
    std::snprintf(text, sizeof text, "%.6g", a.reference_points.data()[i]);
    a.reference_points.data()[i] = std::strtod(text, nullptr);
  }
  a.reference_faces.resize(sphere.F.rows() + 1, 3);
  a.reference_faces << sphere.F, Eigen::RowVector3i(0, 0, 1);
  const std::string bytes = pack_cager(a);
  ASSERT_EQ(describe_cager(bytes, "memory").point_codec, "decimal ranks");
  expect_same_mesh_and_metadata(a, unpack_cager(bytes, "memory"));
}

TEST(CagerFile, FacesKeepTheirOrderAndCornerRotationWhateverTheOrder) {
  CagerArchive a = make_archive(3);
  std::mt19937 rng(11);
  // shuffled triangles with rotated corners: meshopt's codec would rotate some back
  std::vector<Index> order(static_cast<std::size_t>(a.reference_faces.rows()));
  std::iota(order.begin(), order.end(), Index{0});
  std::shuffle(order.begin(), order.end(), rng);
  Eigen::MatrixXi F(a.reference_faces.rows(), 3);
  for (Index t = 0; t < F.rows(); ++t) {
    const int r = static_cast<int>(rng() % 3);
    for (int c = 0; c < 3; ++c) F(t, c) = a.reference_faces(order[static_cast<std::size_t>(t)], (c + r) % 3);
  }
  a.reference_faces = F;
  EXPECT_EQ(unpack_cager(pack_cager(a), "memory").reference_faces, F);
  // both face codecs are exercised: meshopt wins on a cache-friendly order
  EXPECT_EQ(describe_cager(pack_cager(a), "memory").face_codec, "corner deltas");
  {
    CagerArchive strip = make_archive(3);
    const Mesh grid = test::box(1, 1, 1, 12, 12, 12);
    strip.reference_points = grid.V;
    strip.reference_faces = grid.F;
    const std::string bytes = pack_cager(strip);
    EXPECT_EQ(unpack_cager(bytes, "memory").reference_faces, grid.F);
    EXPECT_EQ(describe_cager(bytes, "memory").face_codec, "meshopt");
  }
  // degenerate and repeated triangles are stored too
  F.row(0) << 1, 1, 2;
  F.row(1) << 5, 5, 5;
  F.row(2) = F.row(3);
  a.reference_faces = F;
  EXPECT_EQ(unpack_cager(pack_cager(a), "memory").reference_faces, F);
}

TEST(CagerFile, PointCloudsWithoutFacesRoundTrip) {
  CagerArchive a = make_archive(4);
  a.reference_faces.resize(0, 3);
  const CagerArchive b = unpack_cager(pack_cager(a), "memory");
  expect_same_mesh_and_metadata(a, b);
  EXPECT_EQ(b.reference_faces.rows(), 0);
}

TEST(CagerFile, StaticAndSingleFrameSequencesRoundTrip) {
  CagerArchive a = make_archive(1);
  a.reference_frame = 0;
  CagerArchive b = unpack_cager(pack_cager(a), "memory");
  EXPECT_EQ(b.cages.cols(), 3);
  // 50 identical frames cost almost nothing more than one
  a.cages = a.cages.replicate(1, 50).eval();
  const std::string bytes = pack_cager(a);
  b = unpack_cager(bytes, "memory");
  for (Index t = 1; t < 50; ++t) EXPECT_EQ(b.cages.middleCols(3 * t, 3), b.cages.leftCols(3));
  const auto& sections = describe_cager(bytes, "memory").sections;
  const auto frames = std::find_if(sections.begin(), sections.end(), [](auto& s) { return s.tag == "FRAM"; });
  ASSERT_NE(frames, sections.end());
  EXPECT_LT(frames->size, 400u);
}

TEST(CagerFile, SmoothMotionCompressesFarBelowRawFloats) {
  CagerArchive a = make_archive(120);
  const std::string bytes = pack_cager(a);
  const CagerInfo info = describe_cager(bytes, "memory");
  const auto frames = std::find_if(info.sections.begin(), info.sections.end(),
                                   [](auto& s) { return s.tag == "FRAM"; });
  ASSERT_NE(frames, info.sections.end());
  const double raw = 12.0 * static_cast<double>(a.cages.size()) / 3.0;  // float32 x, y, z
  EXPECT_LT(static_cast<double>(frames->size), raw / 4.0);
  EXPECT_FALSE(info.predictor.empty());
}

TEST(CagerFile, DescribeReportsTheLayoutAndCounts) {
  const CagerArchive a = make_archive(7);
  const std::string bytes = pack_cager(a, {.bits = 14});
  const CagerInfo info = describe_cager(bytes, "memory");
  EXPECT_EQ(info.version_major, 1);
  EXPECT_EQ(info.file_size, bytes.size());
  EXPECT_EQ(info.points, a.reference_points.rows());
  EXPECT_EQ(info.faces, a.reference_faces.rows());
  EXPECT_EQ(info.cage_vertices, a.cage_vertices.rows());
  EXPECT_EQ(info.cage_faces, a.cage_faces.rows());
  EXPECT_EQ(info.unknowns, a.cages.rows());
  EXPECT_EQ(info.frames, 7);
  EXPECT_EQ(info.bits, 14);
  EXPECT_EQ(info.reference_frame, a.reference_frame);
  EXPECT_EQ(info.raw_frame_bytes, static_cast<std::uint64_t>(a.reference_points.rows()) * 7 * 12);
  std::uint64_t covered = 32 + 24 * info.sections.size();
  for (const auto& s : info.sections) {
    EXPECT_EQ(s.offset, covered) << s.tag;
    covered += s.size;
  }
  EXPECT_EQ(covered, bytes.size());
  std::vector<std::string> tags;
  for (const auto& s : info.sections) tags.push_back(s.tag);
  EXPECT_EQ(tags, (std::vector<std::string>{"META", "COOR", "PNTS", "FACE", "CAGE", "FRAM"}));
}

TEST(CagerFile, PackingIsDeterministic) {
  const CagerArchive a = make_archive(5);
  EXPECT_EQ(pack_cager(a), pack_cager(a));
}

TEST(CagerFile, FlippingAnyByteIsRejectedWithAFormatError) {
  const std::string bytes = pack_cager(make_archive(3));
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (unsigned char mask : {0x01, 0x80, 0xFF}) {
      std::string bad = bytes;
      bad[i] = static_cast<char>(bad[i] ^ mask);
      EXPECT_THROW(unpack_cager(bad, "bad.cager"), FormatError) << "byte " << i;
    }
  }
}

TEST(CagerFile, CuttingAtAnyLengthIsRejectedWithAFormatError) {
  const std::string bytes = pack_cager(make_archive(3));
  for (std::size_t n = 0; n < bytes.size(); ++n)
    EXPECT_THROW(unpack_cager(std::string_view(bytes).substr(0, n), "cut.cager"), FormatError) << n;
  EXPECT_THROW(unpack_cager(bytes + "x", "long.cager"), FormatError);
}

TEST(CagerFile, WithoutChecksumsCorruptionStillNeverEscapesAsAnythingButAnError) {
  // the parsers behind the checksums must stand on their own; the second
  // file has float32 points (decimal ranks) and row steps
  CagerArchive f = make_archive(3);
  const Mesh sphere = test::icosphere(3);
  f.reference_faces = sphere.F;
  f.reference_points = 0.7 * sphere.V;
  for (Index i = 0; i < f.reference_points.size(); ++i) {  // float32 rounded from 6-digit text
    char text[64];
    std::snprintf(text, sizeof text, "%.6g", f.reference_points.data()[i]);
    f.reference_points.data()[i] = static_cast<double>(std::strtof(text, nullptr));
  }
  const std::string floats =
      pack_cager(f, {.influence = Eigen::VectorXd::LinSpaced(f.cages.rows(), 0.01, 1.0)});
  ASSERT_EQ(describe_cager(floats, "memory").point_codec, "decimal ranks");
  const UnpackOptions unchecked{.verify_checksums = false, .max_decoded_bytes = 1u << 26};
  std::mt19937 rng(5);
  int rejected = 0;
  for (const std::string& bytes : {pack_cager(make_archive(3)), floats}) {
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      std::string bad = bytes;
      bad[i] = static_cast<char>(rng() & 0xFF);
      try {
        const CagerArchive a = unpack_cager(bad, "bad.cager", unchecked);
        EXPECT_TRUE(a.cages.allFinite());
        EXPECT_TRUE(a.reference_points.allFinite());
        if (a.reference_faces.size() > 0) {
          EXPECT_GE(a.reference_faces.minCoeff(), 0);
          EXPECT_LT(a.reference_faces.maxCoeff(), a.reference_points.rows());
        }
      } catch (const Error&) {
        ++rejected;
      }
    }
  }
  EXPECT_GT(rejected, 0);
}

TEST(CagerFile, ErrorsNameTheFileAndTheProblem) {
  const std::string bytes = pack_cager(make_archive(3));
  auto message = [](const std::string& data) -> std::string {
    try {
      unpack_cager(data, "x.cager");
    } catch (const FormatError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message("hello").find("x.cager"), std::string::npos);
  EXPECT_NE(message("hello").find("magic"), std::string::npos);
  std::string future = bytes;
  future[8] = 3;  // major version 3
  EXPECT_NE(message(future).find("unsupported version 3"), std::string::npos);
  EXPECT_NE(message(bytes.substr(0, bytes.size() - 1)).find("truncated"), std::string::npos);
  std::string flipped = bytes;
  flipped[bytes.size() - 3] ^= 0x10;
  EXPECT_NE(message(flipped).find("checksum"), std::string::npos);
}

TEST(CagerFile, TheDecoderRefusesToAllocateBeyondItsBudget) {
  const CagerArchive a = make_archive(6);
  const std::string bytes = pack_cager(a);
  EXPECT_THROW(unpack_cager(bytes, "memory", {.max_decoded_bytes = 1000}), FormatError);
  EXPECT_NO_THROW(unpack_cager(bytes, "memory", {.max_decoded_bytes = 1u << 24}));
}

// Crafted files: the fields of a valid file changed, every checksum then
// recomputed, so only the decoder's own bounds stand in the way.

std::uint32_t crc32_of(std::string_view bytes, std::uint32_t crc = 0) {
  crc = ~crc;
  for (unsigned char b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
  }
  return ~crc;
}

std::uint64_t read_le(const std::string& bytes, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
  return v;
}

void write_le(std::string& bytes, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) bytes[at + i] = static_cast<char>((v >> (8 * i)) & 0xFFu);
}

/// Offset of the payload of section `tag`.
std::size_t section_offset(const std::string& bytes, const std::string& tag) {
  const auto count = static_cast<std::size_t>(read_le(bytes, 12, 4));
  for (std::size_t e = 0; e < count; ++e)
    if (bytes.compare(32 + 24 * e, 4, tag) == 0) return static_cast<std::size_t>(read_le(bytes, 32 + 24 * e + 8, 8));
  ADD_FAILURE() << "no section " << tag;
  return 0;
}

/// Recomputes every section's CRC and the header's.
void reseal(std::string& bytes) {
  const auto count = static_cast<std::size_t>(read_le(bytes, 12, 4));
  for (std::size_t e = 0; e < count; ++e) {
    const std::size_t entry = 32 + 24 * e;
    const auto offset = static_cast<std::size_t>(read_le(bytes, entry + 8, 8));
    const auto size = static_cast<std::size_t>(read_le(bytes, entry + 16, 8));
    write_le(bytes, entry + 4, crc32_of(std::string_view(bytes).substr(offset, size)), 4);
  }
  const std::uint32_t head = crc32_of(std::string_view(bytes).substr(0, 28));
  write_le(bytes, 28, crc32_of(std::string_view(bytes).substr(32, 24 * count), head), 4);
}

/// The FormatError message unpacking `bytes` gives ("" if none).
std::string rejection(const std::string& bytes, const UnpackOptions& options = {}) {
  try {
    unpack_cager(bytes, "crafted.cager", options);
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

TEST(CagerFile, ResealedFilesStillDecode) {
  std::string bytes = pack_cager(make_archive(3));
  reseal(bytes);
  EXPECT_EQ(rejection(bytes), "");
}

TEST(CagerFile, AHarmonicGridTooLargeToSolveIsRejectedBeforeItIsBuilt) {
  std::string bytes = pack_cager(make_archive(3, CoordinateSystem::harmonic));
  const std::size_t coor = section_offset(bytes, "COOR");
  for (std::uint32_t resolution : {1024u, 4096u}) {
    write_le(bytes, coor + 4, resolution, 4);
    reseal(bytes);
    const std::string why = rejection(bytes);
    EXPECT_NE(why.find("crafted.cager: section COOR: harmonic coordinates at resolution " +
                       std::to_string(resolution)), std::string::npos) << why;
    EXPECT_NE(why.find("nodes"), std::string::npos) << why;
    EXPECT_THROW(describe_cager(bytes, "crafted.cager"), FormatError);
  }
  for (std::uint32_t resolution : {2u, 5000u, 0x7FFFFFFFu}) {
    write_le(bytes, coor + 4, resolution, 4);
    reseal(bytes);
    EXPECT_NE(rejection(bytes).find("outside [4, 4096]"), std::string::npos) << resolution;
  }
  // The bound is on the grid, not on the resolution: a caller may raise it.
  write_le(bytes, coor + 4, 200, 4);
  reseal(bytes);
  EXPECT_NE(rejection(bytes).find("nodes"), std::string::npos);
  EXPECT_EQ(rejection(bytes, {.max_hc_grid_nodes = std::uint64_t{1} << 24}), "");
  // and the writer refuses what a decoder would.
  CagerArchive a = make_archive(3, CoordinateSystem::harmonic);
  a.coordinates.harmonic.resolution = 1024;
  EXPECT_THROW(pack_cager(a), InvalidInputError);
}

TEST(CagerFile, FramesTooLargeToDecodeAreRejectedBeforeTheirCountsAreUsed) {
  // A small file (one point repeated, a still cage) whose frames would take
  // 2^18 x 3 x 2^14 doubles (103 GB) to decode.
  CagerArchive a = make_archive(1);
  a.reference_points = Eigen::MatrixXd::Zero(Index{1} << 18, 3);
  a.reference_faces.resize(0, 3);
  a.cages = a.cage_vertices.replicate(1, Index{1} << 14);
  a.reference_frame = 0;
  const std::string bytes = pack_cager(a, {.zstd_level = 1});
  EXPECT_LT(bytes.size(), std::size_t{1} << 20);
  const std::string why = rejection(bytes);
  EXPECT_NE(why.find("crafted.cager: decoding the frames (points x 3 x frames): claims 262144 x 3 x 16384"),
            std::string::npos) << why;
  // Within the budget it decodes.
  a.cages = a.cage_vertices.replicate(1, 4);
  EXPECT_EQ(rejection(pack_cager(a, {.zstd_level = 1})), "");
}

TEST(CagerFile, HugeCountsInAResealedFileAreFormatErrors) {
  const std::string good = pack_cager(make_archive(3, CoordinateSystem::green));
  struct Field {
    const char* tag;
    std::size_t at;
  };
  // The counts of points, faces, frames, cage vertices, cage faces and
  // unknowns, and the frames' count in FRAM.
  for (const Field f : {Field{"PNTS", 0}, Field{"FACE", 0}, Field{"META", 0}, Field{"CAGE", 4},
                        Field{"FRAM", 0}, Field{"FRAM", 4}}) {
    for (std::uint32_t value : {0xFFFFFFFFu, 0x80000000u, 0x01000000u}) {
      std::string bytes = good;
      write_le(bytes, section_offset(bytes, f.tag) + f.at, value, 4);
      reseal(bytes);
      std::string why;
      EXPECT_NO_THROW(why = rejection(bytes)) << f.tag << " " << value;
      EXPECT_NE(why.find("crafted.cager"), std::string::npos) << f.tag << "+" << f.at << " = " << value;
    }
  }
}

TEST(CagerFile, PackRejectsInconsistentInput) {
  const CagerArchive good = make_archive(4);
  auto rejects = [](CagerArchive a, PackOptions o = {}) { EXPECT_THROW(pack_cager(a, o), InvalidInputError); };
  CagerArchive a = good;
  a.reference_points(0, 0) = std::nan("");
  rejects(a);
  a = good;
  a.reference_faces(0, 0) = static_cast<int>(good.reference_points.rows());
  rejects(a);
  a = good;
  a.cage_faces(2, 1) = -1;
  rejects(a);
  a = good;
  a.cages = good.cages.topRows(good.cages.rows() - 1).eval();
  rejects(a);
  a = good;
  a.cages = good.cages.leftCols(4).eval();
  rejects(a);
  a = good;
  a.cages(1, 1) = INFINITY;
  rejects(a);
  a = good;
  a.reference_frame = 4;
  rejects(a);
  a = good;
  a.fps = 0;
  rejects(a);
  rejects(good, {.bits = 1});
  rejects(good, {.bits = 25});
  rejects(good, {.zstd_level = 0});
  // face vectors only belong to Green coordinates
  a = good;
  Eigen::MatrixXd extra(good.cages.rows() + good.cage_faces.rows(), good.cages.cols());
  extra << good.cages, Eigen::MatrixXd::Zero(good.cage_faces.rows(), good.cages.cols());
  a.cages = extra;
  rejects(a);
  a.coordinates.system = CoordinateSystem::green;
  EXPECT_NO_THROW(pack_cager(a));
}

TEST(CagerFile, FilesRoundTripAndMissingFilesAreIoErrors) {
  const auto path = std::filesystem::temp_directory_path() / "cager_test_roundtrip.cager";
  const CagerArchive a = make_archive(5, CoordinateSystem::harmonic);
  write_cager_file(path.string(), a);
  const CagerArchive b = read_cager_file(path.string());
  expect_same_mesh_and_metadata(a, b);
  std::filesystem::remove(path);
  EXPECT_THROW(read_cager_file(path.string()), IoError);
}

TEST(CagerFile, TheSambaMeshRoundTripsBitExactly) {
  const std::string dir = test::shared_dataset("samba");
  if (dir.empty()) GTEST_SKIP() << "shared data absent";
  const Mesh mesh = read_obj(dir + "/reference.obj");
  const Mesh cage = read_obj(dir + "/cage.obj");
  CagerArchive a;
  a.reference_points = mesh.V;
  a.reference_faces = mesh.F;
  a.cage_vertices = cage.V;
  a.cage_faces = cage.F;
  a.cages = test::animate_cage(cage.V, 4, "bend");
  const std::string bytes = pack_cager(a);
  const CagerArchive b = unpack_cager(bytes, "samba.cager");
  expect_same_mesh_and_metadata(a, b);
  // reference.obj prints float32 values with %.9g
  EXPECT_EQ(describe_cager(bytes, "samba.cager").point_precision_bytes, 4);
  EXPECT_EQ(describe_cager(bytes, "samba.cager").point_decimal_digits, 9);
}

}  // namespace
}  // namespace cager

namespace cager {
namespace {

/// make_archive with coordinate corrections on three points.
CagerArchive make_corrected_archive() {
  CagerArchive a = make_archive(4);
  a.corrections.points = (Eigen::VectorXi(3) << 2, 9, 40).finished();
  a.corrections.offsets = (Eigen::VectorXi(4) << 0, 2, 5, 6).finished();
  a.corrections.columns = (Eigen::VectorXi(6) << 0, 7, 1, 2, 11, 3).finished();
  a.corrections.values = (Eigen::VectorXf(6) << 0.25f, -0.25f, 1.0f / 65536, -3.5f, 3.5f, 0.0f).finished();
  return a;
}

TEST(CagerFile, CoordinateCorrectionsRoundTripExactlyInAVersionTwoFile) {
  const CagerArchive a = make_corrected_archive();
  const std::string bytes = pack_cager(a);
  const CagerArchive b = unpack_cager(bytes, "corrected.cager");
  expect_same_mesh_and_metadata(a, b);
  EXPECT_EQ(b.corrections.points, a.corrections.points);
  EXPECT_EQ(b.corrections.offsets, a.corrections.offsets);
  EXPECT_EQ(b.corrections.columns, a.corrections.columns);
  EXPECT_EQ(std::memcmp(b.corrections.values.data(), a.corrections.values.data(), 6 * sizeof(float)), 0);
  // A file with corrections is 2.0 (a 1.x reader refuses it instead of
  // decoding without them); one without stays 1.1 and has no CORR.
  const CagerInfo info = describe_cager(bytes, "corrected.cager");
  EXPECT_EQ(info.version_major, 2);
  EXPECT_EQ(info.sections.back().tag, "CORR");
  const CagerInfo plain = describe_cager(pack_cager(make_archive(4)), "plain.cager");
  EXPECT_EQ(plain.version_major, 1);
  EXPECT_EQ(plain.version_minor, 1);
  EXPECT_EQ(unpack_cager(pack_cager(make_archive(4)), "plain.cager").corrections.size(), 0);
}

TEST(CagerFile, CorruptedCorrectionsAreFormatErrors) {
  const std::string good = pack_cager(make_corrected_archive());
  for (std::size_t i = section_offset(good, "CORR"); i < good.size(); ++i) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ 0x5A);
    EXPECT_THROW(unpack_cager(bad, "bad.cager"), FormatError) << "byte " << i;
  }
  // Counts beyond the mesh and the unknowns, resealed so the checksums pass.
  for (std::uint32_t value : {0xFFFFFFFFu, 0x01000000u, 100000u}) {
    for (std::size_t at : {std::size_t{0}, std::size_t{4}}) {
      std::string bytes = good;
      write_le(bytes, section_offset(bytes, "CORR") + at, value, 4);
      reseal(bytes);
      std::string why;
      EXPECT_NO_THROW(why = rejection(bytes)) << at << " " << value;
      EXPECT_NE(why.find("crafted.cager"), std::string::npos) << at << " = " << value;
    }
  }
  CagerArchive a = make_corrected_archive();
  a.corrections.columns(0) = static_cast<int>(a.cages.rows());  // out of range
  EXPECT_THROW(pack_cager(a), InvalidInputError);
  a = make_corrected_archive();
  a.corrections.values(2) = 1e-7f;  // not on the 2^-16 grid the file stores exactly
  EXPECT_THROW(pack_cager(a), InvalidInputError);
}

}  // namespace
}  // namespace cager
