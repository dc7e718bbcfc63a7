#include <cager/errors.hpp>
#include <cager/io/npy.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace cager::test {
namespace {

/// An .npy file of the given version, header dict and raw data bytes, with
/// the dict padded like NumPy pads it.
std::string npy(int major, std::string dict, const std::string& data) {
  const std::size_t prefix = major == 1 ? 10 : 12;
  const std::size_t unpadded = prefix + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(major);
  out += '\0';
  if (major == 1) {
    const auto len = static_cast<std::uint16_t>(dict.size());
    out.append(reinterpret_cast<const char*>(&len), 2);
  } else {
    const auto len = static_cast<std::uint32_t>(dict.size());
    out.append(reinterpret_cast<const char*>(&len), 4);
  }
  return out + dict + data;
}

/// Raw bytes of `values` as T, optionally byte-swapped (big-endian).
template <typename T>
std::string raw(const std::vector<T>& values, bool big = false) {
  std::string out;
  for (T v : values) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
  }
  return out;
}

std::string dict(const std::string& descr, bool fortran, const std::string& shape) {
  return "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
         ", 'shape': " + shape + ", }";
}

class NpyTest : public ::testing::Test {
 protected:
  std::string put(const std::string& bytes) {
    const std::string path = dir_.file("a.npy");
    write_bytes(path, bytes);
    return path;
  }
  ScratchDir dir_;
};

TEST_F(NpyTest, Float64RoundTripIsBitExact) {
  Eigen::MatrixXd A = random_points(9, -1e6, 1e6, 2);
  A(0, 0) = -0.0;
  A(1, 1) = std::numeric_limits<double>::denorm_min();
  A(2, 2) = std::numeric_limits<double>::quiet_NaN();
  A(3, 0) = -std::numeric_limits<double>::infinity();
  const std::string path = dir_.file("a.npy");
  write_npy(path, A);
  const Eigen::MatrixXd B = read_npy(path);
  ASSERT_EQ(B.rows(), 9);
  ASSERT_EQ(B.cols(), 3);
  for (Index i = 0; i < 9; ++i)
    for (Index j = 0; j < 3; ++j)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(B(i, j)), std::bit_cast<std::uint64_t>(A(i, j)));
}

TEST_F(NpyTest, WritesNumpysExactHeader) {
  const std::string path = dir_.file("a.npy");
  Eigen::MatrixXd A(2, 3);
  A << 1, 2, 3, 4, 5, 6;
  write_npy(path, A);
  const std::string bytes = read_bytes(path);
  // What numpy.save writes for np.array([[1,2,3],[4,5,6]], dtype='<f8').
  EXPECT_EQ(bytes, npy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }",
                       raw<double>({1, 2, 3, 4, 5, 6})));
  EXPECT_EQ(bytes.size() % 64, 48u);  // header of 128 bytes, then 48 data bytes
}

TEST_F(NpyTest, Int32RoundTrip) {
  Eigen::MatrixXi F(4, 3);
  F << 0, 1, 2, -7, 2147483647, -2147483647 - 1, 5, 6, 7, 8, 9, 10;
  const std::string path = dir_.file("f.npy");
  write_npy(path, F);
  EXPECT_EQ(read_npy_int(path), F);
  EXPECT_EQ(read_npy(path), F.cast<double>());
  const Eigen::MatrixXi column = F.col(1);
  write_npy(path, column);
  EXPECT_EQ(read_npy_int(path), column);
  EXPECT_NE(read_bytes(path).find("'shape': (4, 1)"), std::string::npos);
}

TEST_F(NpyTest, ReadsEveryDtypeAndByteOrder) {
  Eigen::MatrixXd expected(2, 2);
  expected << 1, 2, 3, 4;
  auto check = [&](const std::string& descr, const std::string& data) {
    const std::string path = put(npy(1, dict(descr, false, "(2, 2)"), data));
    EXPECT_EQ(read_npy(path), expected) << descr;
    EXPECT_EQ(read_npy_int(path), expected.cast<int>()) << descr;
  };
  check("<f8", raw<double>({1, 2, 3, 4}));
  check(">f8", raw<double>({1, 2, 3, 4}, true));
  check("<f4", raw<float>({1, 2, 3, 4}));
  check(">f4", raw<float>({1, 2, 3, 4}, true));
  check("=f4", raw<float>({1, 2, 3, 4}));
  check("<i4", raw<std::int32_t>({1, 2, 3, 4}));
  check(">i4", raw<std::int32_t>({1, 2, 3, 4}, true));
  check("<i8", raw<std::int64_t>({1, 2, 3, 4}));
  check(">i8", raw<std::int64_t>({1, 2, 3, 4}, true));
  check("<i2", raw<std::int16_t>({1, 2, 3, 4}));
  check(">u2", raw<std::uint16_t>({1, 2, 3, 4}, true));
  check("<u4", raw<std::uint32_t>({1, 2, 3, 4}));
  check("<u8", raw<std::uint64_t>({1, 2, 3, 4}));
  check("|u1", raw<std::uint8_t>({1, 2, 3, 4}));
  check("|i1", raw<std::int8_t>({1, 2, 3, 4}));
}

TEST_F(NpyTest, NegativeAndBoolValues) {
  EXPECT_EQ(read_npy(put(npy(1, dict("|i1", false, "(2,)"), raw<std::int8_t>({-128, 127})))),
            Eigen::Vector2d(-128, 127));
  EXPECT_EQ(read_npy_int(put(npy(1, dict("|b1", false, "(3,)"), raw<std::uint8_t>({1, 0, 1})))),
            Eigen::Vector3i(1, 0, 1));
}

TEST_F(NpyTest, FortranOrderAndOneDimensional) {
  Eigen::MatrixXd expected(2, 3);
  expected << 1, 2, 3, 4, 5, 6;
  // Column-major storage of the same matrix.
  EXPECT_EQ(read_npy(put(npy(1, dict("<f8", true, "(2, 3)"), raw<double>({1, 4, 2, 5, 3, 6})))),
            expected);
  const Eigen::MatrixXd column = read_npy(put(npy(1, dict("<f8", false, "(3,)"), raw<double>({7, 8, 9}))));
  EXPECT_EQ(column.rows(), 3);
  EXPECT_EQ(column.cols(), 1);
  EXPECT_EQ(column, Eigen::Vector3d(7, 8, 9));
  EXPECT_EQ(read_npy(put(npy(1, dict("<f8", false, "(0, 3)"), ""))).rows(), 0);
}

TEST_F(NpyTest, Versions2And3AndHeaderVariants) {
  const Eigen::Vector2d expected(1.5, -2.5);
  const std::string data = raw<double>({1.5, -2.5});
  EXPECT_EQ(read_npy(put(npy(2, dict("<f8", false, "(2,)"), data))), expected);
  EXPECT_EQ(read_npy(put(npy(3, dict("<f8", false, "(2,)"), data))), expected);
  // Other key order, double quotes, no trailing comma, Python 2 longs.
  EXPECT_EQ(read_npy(put(npy(1, "{\"shape\": (2L, 1L), \"fortran_order\": False, \"descr\": \"<f8\"}", data))),
            Eigen::MatrixXd(expected));
}

TEST_F(NpyTest, IntReaderRejectsNonIntegers) {
  const std::string p1 = put(npy(1, dict("<f8", false, "(2,)"), raw<double>({1.0, 2.5})));
  expect_format_error([&] { read_npy_int(p1); }, p1, 0, "element (1, 0)");
  const std::string p2 = put(npy(1, dict("<i8", false, "(1,)"), raw<std::int64_t>({1LL << 40})));
  expect_format_error([&] { read_npy_int(p2); }, p2, 0, "does not fit int32");
  const std::string p3 = put(npy(1, dict("<f4", false, "(1,)"), raw<float>({std::nanf("")})));
  expect_format_error([&] { read_npy_int(p3); }, p3, 0, "not an int32");
}

struct BadNpy {
  const char* name;
  std::string bytes;
  const char* fragment;
};

class NpyRejects : public ::testing::TestWithParam<BadNpy> {};

TEST_P(NpyRejects, WithTheFileName) {
  ScratchDir dir;
  const std::string path = dir.file("bad.npy");
  write_bytes(path, GetParam().bytes);
  expect_format_error([&] { read_npy(path); }, path, 0, GetParam().fragment);
  expect_format_error([&] { read_npy_int(path); }, path, 0, GetParam().fragment);
}

const std::string kTwo = raw<double>({1, 2});

INSTANTIATE_TEST_SUITE_P(
    Npy, NpyRejects,
    ::testing::Values(
        BadNpy{"empty", "", "truncated"},
        BadNpy{"magic", "\x93NUMPZ" + npy(1, dict("<f8", false, "(2,)"), kTwo).substr(6), "bad magic"},
        BadNpy{"version", [] { std::string b = npy(1, dict("<f8", false, "(2,)"), kTwo); b[6] = 4; return b; }(),
               "version 4.0"},
        BadNpy{"header_past_end", npy(1, dict("<f8", false, "(2,)"), kTwo).substr(0, 40), "truncated NPY header"},
        BadNpy{"truncated_data", npy(1, dict("<f8", false, "(2,)"), kTwo.substr(0, 15)),
               "truncated NPY data: shape (2, 1) needs 16 bytes, the file has 15"},
        BadNpy{"trailing_data", npy(1, dict("<f8", false, "(2,)"), kTwo + "x"), "oversized"},
        BadNpy{"huge_shape", npy(1, dict("<f8", false, "(9223372036854775807, 9223372036854775807)"), kTwo),
               "more than 2^64"},
        BadNpy{"three_dims", npy(1, dict("<f8", false, "(1, 1, 2)"), kTwo), "3 dimensions"},
        BadNpy{"scalar", npy(1, dict("<f8", false, "()"), raw<double>({1})), "0 dimensions"},
        BadNpy{"int_not_tuple", npy(1, dict("<f8", false, "(2)"), kTwo), "(n,)"},
        BadNpy{"negative_dim", npy(1, dict("<f8", false, "(-2,)"), kTwo), "bad dimension"},
        BadNpy{"dtype_complex", npy(1, dict("<c16", false, "(1,)"), kTwo), "unsupported dtype"},
        BadNpy{"dtype_half", npy(1, dict("<f2", false, "(8,)"), kTwo), "unsupported dtype"},
        BadNpy{"dtype_structured", npy(1, "{'descr': [('x', '<f8')], 'fortran_order': False, 'shape': (2,), }", kTwo),
               "quoted string"},
        BadNpy{"dtype_order", npy(1, dict("|f8", false, "(2,)"), kTwo), "byte order '|'"},
        BadNpy{"dtype_garbage", npy(1, dict("<f8x", false, "(2,)"), kTwo), "unsupported dtype"},
        BadNpy{"missing_key", npy(1, "{'descr': '<f8', 'shape': (2,), }", kTwo), "lacks"},
        BadNpy{"duplicate_key", npy(1, "{'descr': '<f8', 'descr': '<f8', 'fortran_order': False, 'shape': (2,)}", kTwo),
               "duplicate key"},
        BadNpy{"unknown_key", npy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'x': 1}", kTwo),
               "unexpected key 'x'"},
        BadNpy{"bad_bool", npy(1, "{'descr': '<f8', 'fortran_order': false, 'shape': (2,), }", kTwo), "True or False"},
        BadNpy{"no_brace", npy(1, "'descr': '<f8'", kTwo), "expected '{'"},
        BadNpy{"unterminated", npy(1, "{'descr: <f8, 'fortran_order': False, 'shape': (2,)}", kTwo), "expected ':'"},
        BadNpy{"text_after_dict", npy(1, dict("<f8", false, "(2,)") + " x", kTwo), "after the header dict"},
        BadNpy{"bool_not_01", npy(1, dict("|b1", false, "(2,)"), raw<std::uint8_t>({1, 2})), "neither 0 nor 1"}),
    [](const ::testing::TestParamInfo<BadNpy>& info) { return std::string(info.param.name); });

TEST(Npy, MissingFileIsIoError) {
  ScratchDir dir;
  const std::string path = dir.file("absent.npy");
  expect_io_error([&] { read_npy(path); }, path);
  expect_io_error([&] { read_npy_int(path); }, path);
}

}  // namespace
}  // namespace cager::test
