#include <cager/errors.hpp>
#include <cager/io/obj.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace cager::test {
namespace {

/// Writes `text` to `name` in `dir`, reads it back as OBJ.
Mesh read_text(const ScratchDir& dir, const std::string& text, const std::string& name = "m.obj") {
  write_bytes(dir.file(name), text);
  return read_obj(dir.file(name));
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

TEST(Obj, RoundTripIsBitExact) {
  ScratchDir dir;
  Mesh m = icosphere(2);
  // Values that need all 17 digits, extremes and signed zero.
  m.V = m.V * (1.0 / 3.0) + random_points(m.V.rows(), -1e-3, 1e-3, 5);
  m.V(0, 0) = -0.0;
  m.V(1, 1) = std::numeric_limits<double>::denorm_min();
  m.V(2, 2) = std::numeric_limits<double>::max();
  m.V(3, 0) = std::numeric_limits<double>::lowest();
  m.V(4, 1) = 0.1 + 0.2;
  m.V(5, 2) = std::numeric_limits<double>::min();
  write_obj(dir.file("m.obj"), m.V, m.F, "a comment\nover two lines");
  const Mesh back = read_obj(dir.file("m.obj"));
  ASSERT_EQ(back.V.rows(), m.V.rows());
  ASSERT_EQ(back.V.cols(), 3);
  for (Index i = 0; i < m.V.rows(); ++i)
    for (Index c = 0; c < 3; ++c) ASSERT_TRUE(same_bits(back.V(i, c), m.V(i, c))) << i << "," << c;
  EXPECT_EQ(back.F, m.F);
  const std::string text = read_bytes(dir.file("m.obj"));
  EXPECT_EQ(text.rfind("# a comment\n# over two lines\nv ", 0), 0u) << text.substr(0, 60);
}

TEST(Obj, WritesNoTemporaryLeftBehind) {
  ScratchDir dir;
  const Mesh m = cube();
  write_obj(dir.file("c.obj"), m.V, m.F);
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
}

TEST(Obj, PointCloudWithoutFaces) {
  ScratchDir dir;
  const Eigen::MatrixXd P = random_points(17, -2, 2);
  write_obj(dir.file("p.obj"), P, Eigen::MatrixXi(0, 3));
  const Mesh back = read_obj(dir.file("p.obj"));
  EXPECT_EQ(back.V, P);
  EXPECT_EQ(back.F.rows(), 0);
  EXPECT_EQ(back.F.cols(), 3);
}

TEST(Obj, KeepsVertexOrderAndUnreferencedVertices) {
  ScratchDir dir;
  // Vertex 1 is unused and vertices 0 and 3 coincide: neither is removed or welded.
  const Mesh m = read_text(dir, "v 0 0 0\nv 9 9 9\nv 1 0 0\nv 0 0 0\nv 0 1 0\nf 1 3 5\nf 4 5 3\n");
  ASSERT_EQ(m.V.rows(), 5);
  EXPECT_EQ(m.V.row(1), Eigen::RowVector3d(9, 9, 9));
  EXPECT_EQ(m.V.row(3), Eigen::RowVector3d(0, 0, 0));
  Eigen::MatrixXi F(2, 3);
  F << 0, 2, 4, 3, 4, 2;
  EXPECT_EQ(m.F, F);
}

TEST(Obj, FanTriangulatesPolygonsInOrder) {
  ScratchDir dir;
  const Mesh m = read_text(dir, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.5 2 0\nv 0 1 0\nf 1 2 3 4 5\n");
  Eigen::MatrixXi F(3, 3);
  F << 0, 1, 2, 0, 2, 3, 0, 3, 4;
  EXPECT_EQ(m.F, F);
}

TEST(Obj, FaceCornerFormsAndNegativeIndices) {
  ScratchDir dir;
  const Mesh m = read_text(dir,
                           "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                           "vt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
                           "f 1/1 2/2 3/3\n"
                           "f 1/1/1 2/2/1 4/3/1\n"
                           "f 1//1 3//1 4//1\n"
                           "f -4 -2 -1\n");
  Eigen::MatrixXi F(4, 3);
  F << 0, 1, 2, 0, 1, 3, 0, 2, 3, 0, 2, 3;
  EXPECT_EQ(m.F, F);
}

TEST(Obj, NegativeIndicesAreRelativeToVerticesSoFar) {
  ScratchDir dir;
  const Mesh m = read_text(dir, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nf -4 -3 -1\n");
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 1, 3;
  EXPECT_EQ(m.F, F);
}

TEST(Obj, IgnoresOtherRecordsCommentsAndExtraValues) {
  ScratchDir dir;
  const Mesh m = read_text(dir,
                           "# comment\r\n"
                           "mtllib m.mtl\r\n"
                           "o thing\r\ng group\r\ns 1\r\nusemtl red\r\n"
                           "v 1 2 3 1.0\r\n"            // w
                           "v 4 5 6 0.1 0.2 0.3\r\n"    // colour
                           "v\t+7  8\t9   # trailing comment\r\n"
                           "\r\n   \r\n"
                           "vn 0 0 1\r\nvt 0.5 0.5\r\nl 1 2\r\n"
                           "f 1 2 3");  // no final newline
  ASSERT_EQ(m.V.rows(), 3);
  Eigen::MatrixXd V(3, 3);
  V << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  EXPECT_EQ(m.V, V);
  EXPECT_EQ(m.F.rows(), 1);
}

TEST(Obj, ParsesLikeStrtod) {
  ScratchDir dir;
  const Mesh m = read_text(dir, "v 1e-3 -2.5E+2 .5\nv 0.1 1e308 -4.9406564584124654e-324\n");
  EXPECT_EQ(m.V(0, 0), 1e-3);
  EXPECT_EQ(m.V(0, 1), -250.0);
  EXPECT_EQ(m.V(0, 2), 0.5);
  EXPECT_EQ(m.V(1, 0), 0.1);
  EXPECT_EQ(m.V(1, 1), 1e308);
  EXPECT_EQ(m.V(1, 2), -std::numeric_limits<double>::denorm_min());
}

TEST(Obj, EmptyFileIsAnEmptyMesh) {
  ScratchDir dir;
  const Mesh m = read_text(dir, "");
  EXPECT_EQ(m.V.rows(), 0);
  EXPECT_EQ(m.V.cols(), 3);
  EXPECT_EQ(m.F.rows(), 0);
}

struct BadObj {
  const char* name;
  const char* text;
  std::size_t line;
  const char* fragment;
};

class ObjRejects : public ::testing::TestWithParam<BadObj> {};

TEST_P(ObjRejects, WithFileAndLine) {
  ScratchDir dir;
  const BadObj& bad = GetParam();
  const std::string path = dir.file("bad.obj");
  write_bytes(path, bad.text);
  expect_format_error([&] { read_obj(path); }, path, bad.line, bad.fragment);
}

INSTANTIATE_TEST_SUITE_P(
    Obj, ObjRejects,
    ::testing::Values(
        BadObj{"bad_number", "v 0 0 0\nv 1 x 0\n", 2, "bad number 'x'"},
        BadObj{"number_with_garbage", "v 1.0abc 0 0\n", 1, "bad number"},
        BadObj{"comma_decimal", "v 1,5 0 0\n", 1, "bad number"},
        BadObj{"missing_coordinate", "# c\nv 1 2\n", 2, "2 coordinates"},
        BadObj{"no_coordinates", "v\n", 1, "0 coordinates"},
        BadObj{"too_many_values", "v 1 2 3 4 5 6 7 8\n", 1, "too many"},
        BadObj{"nan", "v 0 0 0\nv nan 0 0\n", 2, "non-finite"},
        BadObj{"inf", "v 0 -inf 0\n", 1, "non-finite"},
        BadObj{"overflow", "v 1e999 0 0\n", 1, "bad number"},
        BadObj{"index_out_of_range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "out of range"},
        BadObj{"index_zero", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4, "index 0"},
        BadObj{"negative_out_of_range", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", 3,
               "out of range"},
        BadObj{"bad_index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3.0\n", 4, "bad vertex index"},
        BadObj{"bad_texture_ref", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n", 4, "bad face corner"},
        BadObj{"empty_index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf /1 2 3\n", 4, "bad vertex index"},
        BadObj{"trailing_slash", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", 4, "bad face corner"},
        BadObj{"two_corners", "v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "2 corners"},
        BadObj{"huge_index", "v 0 0 0\nf 1 2 99999999999999999999\n", 2, "bad vertex index"},
        // 19 digits: more than int64 holds, refused before it overflows
        BadObj{"nineteen_digit_index", "v 0 0 0\nf 1 1 9999999999999999999\n", 2,
               "bad vertex index '9999999999999999999'"},
        BadObj{"nineteen_digit_texture_ref", "v 0 0 0\nf 1/9999999999999999999 1 1\n", 2,
               "bad face corner"},
        BadObj{"nineteen_digit_normal_ref", "v 0 0 0\nf 1//-9999999999999999999 1 1\n", 2,
               "bad face corner"},
        BadObj{"unknown_record", "v 0 0 0\nvx 1 2 3\n", 2, "unknown record 'vx'"},
        BadObj{"binary_garbage", "v 0 0 0\n\x01\x02\xff\n", 2, "unknown record"},
        BadObj{"forward_reference_past_end", "f 1 2 3\nv 0 0 0\nv 1 0 0\n", 1, "out of range"}),
    [](const ::testing::TestParamInfo<BadObj>& info) { return std::string(info.param.name); });

TEST(Obj, MissingFileIsIoError) {
  ScratchDir dir;
  const std::string path = dir.file("absent.obj");
  expect_io_error([&] { read_obj(path); }, path);
}

TEST(Obj, DirectoryIsIoError) {
  ScratchDir dir;
  expect_io_error([&] { read_obj(dir.path().string()); }, dir.path().string());
}

TEST(Obj, WriteRejectsBadInput) {
  ScratchDir dir;
  const Mesh m = cube();
  Eigen::MatrixXd V = m.V;
  V(2, 1) = std::nan("");
  EXPECT_THROW(write_obj(dir.file("a.obj"), V, m.F), InvalidInputError);
  Eigen::MatrixXi F = m.F;
  F(0, 0) = 8;
  EXPECT_THROW(write_obj(dir.file("b.obj"), m.V, F), InvalidInputError);
  EXPECT_THROW(write_obj(dir.file("c.obj"), Eigen::MatrixXd(3, 2), Eigen::MatrixXi(0, 3)),
               InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir.file("a.obj")));
}

TEST(Obj, WriteToMissingDirectoryIsIoError) {
  ScratchDir dir;
  const Mesh m = cube();
  const std::string path = dir.file("no/such/dir/c.obj");
  expect_io_error([&] { write_obj(path, m.V, m.F); }, path);
}

}  // namespace
}  // namespace cager::test
