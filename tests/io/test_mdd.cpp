#include <cager/errors.hpp>
#include <cager/io/mdd.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace cager::test {
namespace {

Eigen::MatrixXd float_values(Index n, Index frames, unsigned seed) {
  return random_points(n * frames, -10, 10, seed).cast<float>().cast<double>().reshaped(n, 3 * frames);
}

/// Big-endian bytes of a 4-byte value, written independently of the reader.
template <typename T>
std::string be(T v) {
  static_assert(sizeof(T) == 4);
  unsigned char b[4];
  std::memcpy(b, &v, 4);
  std::reverse(b, b + 4);  // the test machine is little-endian (checked below)
  return std::string(reinterpret_cast<const char*>(b), 4);
}

TEST(Mdd, HostIsLittleEndianForTheseByteLevelTests) {
  const std::uint32_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  ASSERT_EQ(first, 1);
}

TEST(Mdd, RoundTripIsBitExactAndBigEndian) {
  ScratchDir dir;
  const Eigen::MatrixXd X = float_values(13, 4, 6);
  const std::string path = dir.file("a.mdd");
  write_mdd(path, X, 24.0, 0.0);
  const std::string bytes = read_bytes(path);
  ASSERT_EQ(bytes.size(), 8u + 4u * 4u + 12u * 4u * 13u);
  // Header and times, big-endian.
  EXPECT_EQ(bytes.substr(0, 4), be<std::int32_t>(4));
  EXPECT_EQ(bytes.substr(4, 4), be<std::int32_t>(13));
  for (int t = 0; t < 4; ++t)
    EXPECT_EQ(bytes.substr(8 + 4 * t, 4), be<float>(static_cast<float>(t / 24.0)));
  // Point j of frame k at 8 + 4 T + 12 (k n + j), big-endian float32.
  for (Index k = 0; k < 4; ++k)
    for (Index j = 0; j < 13; ++j)
      for (Index c = 0; c < 3; ++c)
        ASSERT_EQ(bytes.substr(static_cast<std::size_t>(24 + 12 * (k * 13 + j) + 4 * c), 4),
                  be<float>(static_cast<float>(X(j, 3 * k + c))));

  const MddContent back = read_mdd_with_times(path);
  EXPECT_EQ(back.sequence.X, X);
  EXPECT_EQ(back.sequence.fps, 24.0);
  EXPECT_EQ(back.sequence.start_frame, 0.0);
  ASSERT_EQ(back.times.size(), 4u);
  for (int t = 0; t < 4; ++t) EXPECT_EQ(back.times[t], static_cast<float>(t / 24.0));
}

TEST(Mdd, ReadsAFileBuiltByHand) {
  ScratchDir dir;
  std::string bytes = be<std::int32_t>(2) + be<std::int32_t>(1) + be<float>(0.5f) + be<float>(1.0f);
  for (float v : {1.0f, -2.0f, 3.5f, 4.0f, 5.0f, -6.25f}) bytes += be<float>(v);
  write_bytes(dir.file("h.mdd"), bytes);
  const MddContent c = read_mdd_with_times(dir.file("h.mdd"));
  Eigen::MatrixXd X(1, 6);
  X << 1, -2, 3.5, 4, 5, -6.25;
  EXPECT_EQ(c.sequence.X, X);
  EXPECT_EQ(c.times, (std::vector<double>{0.5, 1.0}));
  EXPECT_EQ(c.sequence.fps, 2.0);
  EXPECT_EQ(c.sequence.start_frame, 1.0);
}

TEST(Mdd, TimingRoundTripsThroughSequenceIo) {
  ScratchDir dir;
  for (const double fps : {24.0, 25.0, 30.0, 60.0, 30000.0 / 1001.0})
    for (const double start : {0.0, 1.0, 100.0}) {
      Sequence seq;
      seq.X = float_values(3, 50, 1);
      seq.fps = fps;
      seq.start_frame = start;
      write_sequence(dir.file("s.mdd"), seq, Eigen::MatrixXi(0, 3));
      const Sequence back = read_sequence(dir.file("s.mdd"));
      EXPECT_EQ(back.X, seq.X);
      if (fps == std::round(fps)) {
        EXPECT_EQ(back.fps, fps);  // snapped back exactly
        EXPECT_EQ(back.start_frame, start);
      } else {
        EXPECT_NEAR(back.fps, fps, 1e-4 * fps);
        EXPECT_NEAR(back.start_frame, start, 1e-3);
      }
    }
}

TEST(Mdd, ConvertsToAndFromPc2KeepingTheTiming) {
  ScratchDir dir;
  const Eigen::MatrixXd X = float_values(5, 6, 2);
  write_pc2(dir.file("a.pc2"), X, 0.0, 1.0);
  write_sequence(dir.file("a.mdd"), read_sequence(dir.file("a.pc2")), Eigen::MatrixXi(0, 3));
  const MddContent c = read_mdd_with_times(dir.file("a.mdd"));
  EXPECT_EQ(c.sequence.X, X);
  for (std::size_t t = 0; t < 6; ++t) EXPECT_EQ(c.times[t], static_cast<float>(t / 24.0));
  write_sequence(dir.file("b.pc2"), c.sequence, Eigen::MatrixXi(0, 3));
  EXPECT_EQ(read_bytes(dir.file("b.pc2")), read_bytes(dir.file("a.pc2")));
}

TEST(Mdd, IrregularTimesKeepDefaultFpsAndRawTimes) {
  ScratchDir dir;
  const Eigen::MatrixXd X = float_values(2, 4, 3);
  const std::vector<double> times = {0.0, 0.1, 0.3, 0.35};
  write_mdd_with_times(dir.file("i.mdd"), X, times);
  const MddContent c = read_mdd_with_times(dir.file("i.mdd"));
  EXPECT_EQ(c.sequence.fps, Sequence{}.fps);
  EXPECT_EQ(c.sequence.start_frame, 0.0);
  ASSERT_EQ(c.times.size(), 4u);
  for (std::size_t t = 0; t < 4; ++t) EXPECT_EQ(c.times[t], static_cast<float>(times[t]));
  EXPECT_EQ(read_mdd(dir.file("i.mdd")).X, X);
}

TEST(Mdd, SingleAndEmptyFrames) {
  ScratchDir dir;
  write_mdd(dir.file("one.mdd"), float_values(3, 1, 1), 24.0, 12.0);
  const Sequence one = read_mdd(dir.file("one.mdd"));
  EXPECT_EQ(one.frames(), 1);
  EXPECT_EQ(one.fps, 24.0);  // one time cannot give a rate: the default stays
  EXPECT_EQ(one.start_frame, 12.0);
  write_mdd(dir.file("none.mdd"), Eigen::MatrixXd(7, 0));
  const Sequence none = read_mdd(dir.file("none.mdd"));
  EXPECT_EQ(none.points(), 7);
  EXPECT_EQ(none.frames(), 0);
}

TEST(Mdd, WriteRejectsBadInput) {
  ScratchDir dir;
  Eigen::MatrixXd X = float_values(2, 2, 1);
  EXPECT_THROW(write_mdd(dir.file("a.mdd"), X, 0.0), InvalidInputError);
  EXPECT_THROW(write_mdd_with_times(dir.file("a.mdd"), X, {0.0}), InvalidInputError);
  EXPECT_THROW(write_mdd_with_times(dir.file("a.mdd"), X, {0.0, std::nan("")}), InvalidInputError);
  X(0, 0) = std::nan("");
  EXPECT_THROW(write_mdd(dir.file("a.mdd"), X), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir.file("a.mdd")));
}

class MddRejects : public ::testing::Test {
 protected:
  void expect_rejected(const std::string& bytes, const std::string& fragment) {
    const std::string path = dir_.file("bad.mdd");
    write_bytes(path, bytes);
    expect_format_error([&] { read_mdd(path); }, path, 0, fragment);
    expect_format_error([&] { read_mdd_with_times(path); }, path, 0, fragment);
  }
  ScratchDir dir_;
};

TEST_F(MddRejects, TruncatedHeader) { expect_rejected(be<std::int32_t>(1), "the file has 4 bytes"); }

TEST_F(MddRejects, NegativeCounts) {
  expect_rejected(be<std::int32_t>(-1) + be<std::int32_t>(2), "negative frame count");
  expect_rejected(be<std::int32_t>(1) + be<std::int32_t>(-2) + be<float>(0), "negative point count");
}

TEST_F(MddRejects, SizeMismatchSaysExpectedAndActualBytes) {
  const std::string head = be<std::int32_t>(2) + be<std::int32_t>(3) + be<float>(0) + be<float>(1);
  expect_rejected(head + std::string(71, '\0'), "2 frames of 3 points need 88 bytes, the file has 87");
  expect_rejected(head + std::string(73, '\0'), "oversized");
  // A little-endian writer's header reads as enormous counts.
  std::string le(8, '\0');
  le[0] = 2;
  le[4] = 3;
  expect_rejected(le + std::string(80, '\0'), "truncated");
  const std::int32_t big = std::numeric_limits<std::int32_t>::max();
  expect_rejected(be(big) + be(big), "more than 2^64");
}

TEST_F(MddRejects, NonFiniteTimeOrValue) {
  write_mdd(dir_.file("ok.mdd"), float_values(4, 3, 2));
  std::string bytes = read_bytes(dir_.file("ok.mdd"));
  std::string bad_time = bytes;
  bad_time.replace(8 + 4 * 1, 4, be(std::numeric_limits<float>::infinity()));
  expect_rejected(bad_time, "non-finite time of frame 1");
  bytes.replace(8 + 12 + 12 * (2 * 4 + 1) + 4, 4, be(std::numeric_limits<float>::quiet_NaN()));
  expect_rejected(bytes, "non-finite value at frame 2, point 1");
}

TEST(Mdd, MissingFileIsIoError) {
  ScratchDir dir;
  const std::string path = dir.file("absent.mdd");
  expect_io_error([&] { read_mdd(path); }, path);
  expect_io_error([&] { read_sequence(path); }, path);
}

}  // namespace
}  // namespace cager::test
