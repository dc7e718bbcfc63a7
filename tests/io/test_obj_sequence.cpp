#include <cager/errors.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/obj_sequence.hpp>
#include <cager/io/sequence_io.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace cager::test {
namespace {

std::vector<std::string> names_of(const std::vector<std::string>& paths) {
  std::vector<std::string> names;
  for (const std::string& p : paths) names.push_back(std::filesystem::path(p).filename().string());
  return names;
}

TEST(NaturalSort, NumbersCompareByValue) {
  EXPECT_TRUE(natural_less("frame_2.obj", "frame_10.obj"));
  EXPECT_FALSE(natural_less("frame_10.obj", "frame_2.obj"));
  EXPECT_TRUE(natural_less("frame_9", "frame_10"));
  EXPECT_TRUE(natural_less("a1b2", "a1b10"));
  EXPECT_TRUE(natural_less("a", "a1"));
  EXPECT_TRUE(natural_less("a2", "b1"));
  EXPECT_TRUE(natural_less("x_0099", "x_100"));
  // Longer than 64 bits.
  EXPECT_TRUE(natural_less("f99999999999999999999", "f100000000000000000000"));
  EXPECT_FALSE(natural_less("same", "same"));
}

TEST(NaturalSort, IsAStrictTotalOrder) {
  std::vector<std::string> names = {"f1",  "f01", "f001", "f2",   "f10", "f010", "g1", "f",
                                    "f1a", "f1b", "f0",   "f00",  "F1",  "f1.obj", "f10.obj"};
  for (const auto& a : names) {
    EXPECT_FALSE(natural_less(a, a)) << a;
    for (const auto& b : names) {
      if (a != b) {
        EXPECT_NE(natural_less(a, b), natural_less(b, a)) << a << " " << b;
      }
      for (const auto& c : names) {
        if (natural_less(a, b) && natural_less(b, c)) {
          EXPECT_TRUE(natural_less(a, c)) << a << " " << b << " " << c;
        }
      }
    }
  }
}

TEST(NaturalSort, SortsShuffledFrameNames) {
  std::vector<std::string> expected;
  for (int i = 0; i < 120; ++i) expected.push_back("frame_" + std::to_string(i) + ".obj");
  std::vector<std::string> shuffled = expected;
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(3));
  std::sort(shuffled.begin(), shuffled.end(),
            [](const std::string& a, const std::string& b) { return natural_less(a, b); });
  EXPECT_EQ(shuffled, expected);
}

TEST(Glob, Wildcards) {
  EXPECT_TRUE(glob_match("*.obj", "frame_1.obj"));
  EXPECT_FALSE(glob_match("*.obj", "frame_1.obj.bak"));
  EXPECT_TRUE(glob_match("frame_?.obj", "frame_7.obj"));
  EXPECT_FALSE(glob_match("frame_?.obj", "frame_17.obj"));
  EXPECT_TRUE(glob_match("frame_[0-9][0-9].obj", "frame_17.obj"));
  EXPECT_FALSE(glob_match("frame_[0-9][0-9].obj", "frame_1a.obj"));
  EXPECT_TRUE(glob_match("[!a]*", "b"));
  EXPECT_FALSE(glob_match("[!a]*", "abc"));
  EXPECT_TRUE(glob_match("[^a]*", "bc"));
  EXPECT_TRUE(glob_match("[]x]", "]"));
  EXPECT_TRUE(glob_match("[a-]", "-"));
  EXPECT_TRUE(glob_match("a[bc", "a[bc"));  // unterminated set is literal
  EXPECT_TRUE(glob_match("*a*b*c*", "xxaxxbxxcxx"));
  EXPECT_FALSE(glob_match("*a*b*c*", "xxaxxcxxbxx"));
  EXPECT_TRUE(glob_match("***", ""));
  EXPECT_FALSE(glob_match("?", ""));
  EXPECT_TRUE(glob_match("", ""));
  EXPECT_FALSE(glob_match("", "a"));
  EXPECT_FALSE(glob_match("*", ".hidden"));
  EXPECT_TRUE(glob_match(".*", ".hidden"));
}

class ObjSequenceTest : public ::testing::Test {
 protected:
  /// Writes frames of a small mesh named as given, frame k offset by k.
  void write_frames(const std::vector<std::string>& names) {
    const Mesh m = tetrahedron();
    for (std::size_t k = 0; k < names.size(); ++k) {
      const Eigen::MatrixXd V = m.V.array() + static_cast<double>(value_of(names[k]));
      write_obj(dir_.file(names[k]), V, m.F);
    }
  }
  /// The frame number in a name like "frame_12.obj".
  static int value_of(const std::string& name) {
    std::string digits;
    for (char c : name)
      if (c >= '0' && c <= '9') digits += c;
    return digits.empty() ? -1 : std::stoi(digits);
  }
  ScratchDir dir_;
};

TEST_F(ObjSequenceTest, DirectoryInNaturalOrder) {
  write_frames({"frame_10.obj", "frame_2.obj", "frame_1.obj", "frame_0.obj", "frame_11.obj"});
  write_bytes(dir_.file("notes.txt"), "not a frame");
  std::filesystem::create_directory(dir_.file("sub.obj"));  // a directory, not a frame
  const std::vector<std::string> files = list_obj_frames(dir_.path().string());
  EXPECT_EQ(names_of(files), (std::vector<std::string>{"frame_0.obj", "frame_1.obj", "frame_2.obj",
                                                       "frame_10.obj", "frame_11.obj"}));
  const Sequence seq = read_obj_sequence(dir_.path().string());
  ASSERT_EQ(seq.frames(), 5);
  const Mesh m = tetrahedron();
  const int order[] = {0, 1, 2, 10, 11};
  for (Index t = 0; t < 5; ++t)
    EXPECT_EQ(seq.frame(t), (m.V.array() + order[t]).matrix()) << t;
}

TEST_F(ObjSequenceTest, GlobInTheFileNamePart) {
  write_frames({"a_1.obj", "a_2.obj", "a_10.obj", "b_1.obj", "a_x.obj"});
  const std::string base = dir_.path().string() + "/";
  EXPECT_EQ(names_of(list_obj_frames(base + "a_*.obj")),
            (std::vector<std::string>{"a_1.obj", "a_2.obj", "a_10.obj", "a_x.obj"}));
  EXPECT_EQ(names_of(list_obj_frames(base + "a_?.obj")),
            (std::vector<std::string>{"a_1.obj", "a_2.obj", "a_x.obj"}));
  EXPECT_EQ(names_of(list_obj_frames(base + "[ab]_1.obj")),
            (std::vector<std::string>{"a_1.obj", "b_1.obj"}));
  EXPECT_EQ(names_of(list_obj_frames(base + "a_[0-9]*.obj")),
            (std::vector<std::string>{"a_1.obj", "a_2.obj", "a_10.obj"}));
  EXPECT_EQ(list_obj_frames(base + "b_1.obj"), std::vector<std::string>{base + "b_1.obj"});
  EXPECT_EQ(read_obj_sequence(base + "a_[0-9]*.obj").frames(), 3);
}

TEST_F(ObjSequenceTest, NothingMatchingIsIoError) {
  write_frames({"a_1.obj"});
  const std::string base = dir_.path().string() + "/";
  expect_io_error([&] { list_obj_frames(base + "z*.obj"); }, base + "z*.obj");
  expect_io_error([&] { list_obj_frames(base + "absent.obj"); }, base + "absent.obj");
  expect_io_error([&] { list_obj_frames(base + "nodir/*.obj"); }, base + "nodir/*.obj");
  std::filesystem::create_directory(dir_.file("empty"));
  expect_io_error([&] { list_obj_frames(dir_.file("empty")); }, dir_.file("empty"));
  EXPECT_THROW(list_obj_frames(base + "*/a_1.obj"), InvalidInputError);
}

TEST_F(ObjSequenceTest, DifferentVertexCountNamesTheFile) {
  write_frames({"f_1.obj", "f_2.obj"});
  const Mesh c = cube();
  write_obj(dir_.file("f_3.obj"), c.V, c.F);
  expect_format_error([&] { read_obj_sequence(dir_.path().string()); }, dir_.file("f_3.obj"), 0,
                      "has 8 vertices");
}

TEST_F(ObjSequenceTest, MalformedFrameReportsItsFileAndLine) {
  write_frames({"f_1.obj", "f_2.obj", "f_3.obj", "f_4.obj"});
  write_bytes(dir_.file("f_2.obj"), "v 0 0 0\nv 1 0 zero\n");
  write_bytes(dir_.file("f_4.obj"), "v 0 0\n");
  // The first bad frame in order is reported, whatever the thread count.
  expect_format_error([&] { read_obj_sequence(dir_.path().string()); }, dir_.file("f_2.obj"), 2,
                      "bad number");
}

TEST_F(ObjSequenceTest, WriteThenReadRoundTrips) {
  const Mesh m = icosphere(1);
  const Eigen::MatrixXd X = random_points(m.V.rows() * 12, -1, 1, 4).reshaped(m.V.rows(), 36);
  const std::string out = dir_.file("out");
  write_obj_sequence(out, X, m.F, "pose");
  const std::vector<std::string> files = list_obj_frames(out);
  ASSERT_EQ(files.size(), 12u);
  EXPECT_EQ(std::filesystem::path(files[0]).filename(), "pose_0000.obj");
  EXPECT_EQ(std::filesystem::path(files[11]).filename(), "pose_0011.obj");
  EXPECT_EQ(read_obj(files[3]).F, m.F);
  EXPECT_EQ(read_obj_sequence(out).X, X);  // %.17g: exact

  Sequence seq;
  seq.X = X;
  write_sequence(dir_.file("via_sequence_io"), seq, m.F);
  EXPECT_EQ(read_sequence(dir_.file("via_sequence_io")).X, X);
  EXPECT_EQ(read_sequence(dir_.file("via_sequence_io") + "/frame_*.obj").X, X);
}

TEST_F(ObjSequenceTest, WriteRejectsBadShape) {
  EXPECT_THROW(write_obj_sequence(dir_.file("o"), Eigen::MatrixXd(4, 5), Eigen::MatrixXi(0, 3)),
               InvalidInputError);
}

}  // namespace
}  // namespace cager::test
