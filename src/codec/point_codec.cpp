#include "codec/point_codec.hpp"

#include "codec/prediction.hpp"

#include <cager/errors.hpp>

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

namespace cager::internal {
namespace {

constexpr int kExponentBias = 46;  // decimal exponents of ranks: [-46, 38] (float32 spans [-45, 38])

// Points block: u32 count, u8 precision (4 or 8), u8 codec, u8 digits, u8 0,
// then a zstd frame of the meshopt vertex stream of count (x, y, z) records.
// digits > 0 (float32 only): each value is the double nearest to the float32
// printed with that many significant digits, as OBJ writers print float32
// data (%.9g), so points read back from such text are stored in 4 bytes and
// still reproduced to the bit.

double float_as_decimal(float f, int digits) {
  std::array<char, 64> text{};
  const auto printed = std::to_chars(text.data(), text.data() + text.size(), static_cast<double>(f),
                                     std::chars_format::general, digits);
  double value = 0;
  std::from_chars(text.data(), printed.ptr, value);
  return value;
}

/// 0 if every value is a float32, the fewest digits d (1 to 9) such that every
/// value is a float32 printed with d significant digits, -1 otherwise.
int float32_digits(const Eigen::MatrixXd& V) {
  auto all = [&](auto&& same) {
    for (Index i = 0; i < V.size(); ++i)
      if (!same(V.data()[i])) return false;
    return true;
  };
  if (all([](double v) { return static_cast<double>(static_cast<float>(v)) == v; })) return 0;
  // The fewest digits that print every value: the decimal-rank codec's
  // ranks then step by one unit of the last digit actually used.
  for (int digits = 1; digits <= 9; ++digits)
    if (all([&](double v) {
          return std::bit_cast<std::uint64_t>(float_as_decimal(static_cast<float>(v), digits)) ==
                 std::bit_cast<std::uint64_t>(v);
        }))
      return digits;
  return -1;
}

// Decimal ranks (points codec 2). A float32 printed with d significant
// digits is +-m 10^(e-d+1) with m in [10^(d-1), 10^d): its rank counts the
// d-digit decimals from 0 up to it, 1 + (e + bias) 9 10^(d-1) + m - 10^(d-1),
// signed (0 for +0). Neighbouring points have nearby ranks, so residuals of a
// prediction from mesh neighbours are small integers, about one unit of the
// last printed digit per unit of distance, where float32 bits would spend
// ten to a hundred.

std::int64_t pow10(int k) {
  std::int64_t p = 1;
  while (k-- > 0) p *= 10;
  return p;
}

/// The value of a rank (digits d in [1, 9]): the double nearest the decimal,
/// or with `as_float` the float32 nearest it; nullopt if out of range.
std::optional<double> rank_value(std::int64_t rank, int d, bool as_float) {
  if (rank == 0) return 0.0;
  const std::int64_t per = 9 * pow10(d - 1);
  const std::uint64_t a = (rank < 0 ? 0 - static_cast<std::uint64_t>(rank) : static_cast<std::uint64_t>(rank)) - 1;
  const std::uint64_t decade = a / static_cast<std::uint64_t>(per);
  if (decade > static_cast<std::uint64_t>(kExponentBias + 38)) return std::nullopt;
  const int e = static_cast<int>(decade) - kExponentBias;
  const std::int64_t m = static_cast<std::int64_t>(a % static_cast<std::uint64_t>(per)) + pow10(d - 1);
  std::array<char, 48> text{};
  char* end = std::to_chars(text.data(), text.data() + 24, m).ptr;
  *end++ = 'e';
  end = std::to_chars(end, text.data() + text.size(), e - d + 1).ptr;
  double v = 0;
  if (as_float) {
    float f = 0;
    const auto parsed = std::from_chars(text.data(), end, f);
    if (parsed.ec != std::errc() || !std::isfinite(f)) return std::nullopt;
    v = static_cast<double>(f);
  } else {
    const auto parsed = std::from_chars(text.data(), end, v);
    if (parsed.ec != std::errc() || !std::isfinite(v)) return std::nullopt;
  }
  return rank < 0 ? -v : v;
}

/// The rank of v printed with d significant digits, if v is exactly the
/// double that rank decodes to (nullopt otherwise, e.g. for -0).
std::optional<std::int64_t> decimal_rank(double v, int d, bool as_float) {
  if (v == 0) return std::signbit(v) ? std::nullopt : std::optional<std::int64_t>(0);
  std::array<char, 64> text{};
  const auto printed = std::to_chars(text.data(), text.data() + text.size(), std::fabs(v),
                                     std::chars_format::scientific, d - 1);
  const std::string_view t(text.data(), static_cast<std::size_t>(printed.ptr - text.data()));
  const std::size_t epos = t.find('e');
  std::int64_t m = 0;
  for (std::size_t i = 0; i < epos; ++i)
    if (t[i] != '.') m = 10 * m + (t[i] - '0');
  int e = 0;
  std::string_view exponent = t.substr(epos + 1);
  if (!exponent.empty() && exponent[0] == '+') exponent.remove_prefix(1);
  std::from_chars(exponent.data(), exponent.data() + exponent.size(), e);
  if (e < -kExponentBias || e > 38 || m < pow10(d - 1) || m >= pow10(d)) return std::nullopt;
  const std::int64_t rank = 1 + (e + kExponentBias) * 9 * pow10(d - 1) + m - pow10(d - 1);
  const std::int64_t signed_rank = v < 0 ? -rank : rank;
  const std::optional<double> back = rank_value(signed_rank, d, as_float);
  if (!back || std::bit_cast<std::uint64_t>(*back) != std::bit_cast<std::uint64_t>(v)) return std::nullopt;
  return signed_rank;
}

/// Prediction of point i's rank on one axis (`axis` holds the ranks of the
/// points before i): the rounded mean of its earlier neighbours, else the
/// previous point, else 0. In 128 bits: a point may have any number of neighbours.
std::int64_t predict_rank(const std::int64_t* axis, const EarlierNeighbours& nb, std::size_t i) {
  const std::uint32_t begin = nb.offsets[i], end = nb.offsets[i + 1];
  if (begin == end) return i > 0 ? axis[i - 1] : 0;
  Int128 sum = 0;
  for (std::uint32_t k = begin; k < end; ++k) sum += axis[nb.list[k]];
  return static_cast<std::int64_t>(round_div<Int128>(sum, end - begin));
}

/// Codec 2 payload (after the block header): u8 planes, then a zstd frame of
/// the byte planes of 3n zigzagged residuals, axis by axis. Empty if some
/// value has no rank.
std::string encode_points_decimal(const Eigen::MatrixXd& V, int digits, const Eigen::MatrixXi& F, int level) {
  const auto n = static_cast<std::size_t>(V.rows());
  std::vector<std::int64_t> ranks(3 * n);
  // float32 values (digits 0): the float32 nearest a decimal of the fewest
  // digits that give every value back (float32 data rounded from text).
  const bool as_float = digits == 0;
  auto rank_all = [&](int d) {
    for (int k = 0; k < 3; ++k)
      for (std::size_t i = 0; i < n; ++i) {
        const std::optional<std::int64_t> r = decimal_rank(V(static_cast<Index>(i), k), d, as_float);
        if (!r) return false;
        ranks[k * n + i] = *r;
      }
    return true;
  };
  if (as_float) {
    for (digits = 1; digits <= 9 && !rank_all(digits);) ++digits;
    if (digits > 9) return {};
  } else if (!rank_all(digits)) {
    return {};
  }
  const EarlierNeighbours nb = earlier_neighbours(V.rows(), F);
  std::vector<std::uint64_t> z(3 * n);
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < n; ++i)
      z[k * n + i] = zigzag(ranks[k * n + i] - predict_rank(ranks.data() + k * n, nb, i));
  int planes = 1;
  const std::string raw = to_planes(z, planes);
  std::string out;
  out += static_cast<char>(as_float ? 1 : 0);
  out += static_cast<char>(digits);
  out += static_cast<char>(planes);
  out += zstd_compress(raw, level);
  return out;
}

/// The decimal-rank payload of a points block (codec 2; `in` after the block
/// header): `digits` from the header, `F` the mesh's checked triangles.
DecodedPoints decode_decimal(ByteReader& in, std::uint32_t count, std::uint8_t digits, const Eigen::MatrixXi& F,
                             DecodeBudget& budget, const std::string& what) {
  const std::uint8_t mode = in.u8();
  const int rank_digits = in.u8();
  if (mode > 1) in.fail("unknown decimal mode " + std::to_string(mode));
  if (rank_digits < 1 || rank_digits > 9) in.fail("bad decimal digits " + std::to_string(rank_digits));
  if ((mode == 1) != (digits == 0)) in.fail("decimal mode and digits disagree");
  const int planes = in.u8();
  if (planes < 1 || planes > 8) in.fail("bad byte-plane count " + std::to_string(planes));
  const std::size_t values = budget.take(count, 3, what);
  const std::size_t raw_size = budget.take(values, static_cast<std::size_t>(planes), what);
  budget.take(values, sizeof(std::int64_t) + sizeof(double), what);
  // the mesh's edges and the neighbour lists built from them
  budget.take(static_cast<std::uint64_t>(F.rows()), 3 * 2 * (sizeof(std::pair<int, int>) + sizeof(int)), what);
  budget.take(count, sizeof(std::uint32_t), what);
  const std::string raw = zstd_decompress(in.rest(), raw_size, true, in);
  const EarlierNeighbours nb = earlier_neighbours(count, F);
  std::vector<std::int64_t> ranks(values);
  DecodedPoints result;
  result.precision = 4;
  result.digits = digits;
  result.codec = kPointsDecimal;
  result.V.resize(count, 3);
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t at = k * static_cast<std::size_t>(count) + i;
      const Int128 rank = static_cast<Int128>(predict_rank(ranks.data() + k * count, nb, i)) +
                          unzigzag(from_planes(raw, values, planes, at));
      if (rank > std::numeric_limits<std::int64_t>::max() || rank < std::numeric_limits<std::int64_t>::min())
        in.fail("decimal rank out of range at point " + std::to_string(i));
      ranks[at] = static_cast<std::int64_t>(rank);
      const std::optional<double> v = rank_value(ranks[at], rank_digits, mode == 1);
      if (!v) in.fail("decimal rank out of range at point " + std::to_string(i));
      result.V(static_cast<Index>(i), k) = *v;
    }
  return result;
}

/// The meshopt payload of a points block (codec 1; `in` after the block header).
DecodedPoints decode_meshopt(ByteReader& in, std::uint32_t count, std::uint8_t precision, std::uint8_t digits,
                             DecodeBudget& budget, const std::string& what) {
  const std::size_t record = 3u * precision;
  const std::size_t raw_size = budget.take(count, record, what);
  budget.take(count, 3 * sizeof(double), what);
  DecodedPoints result;
  result.precision = precision;
  result.digits = digits;
  result.codec = kPointsMeshopt;
  result.V.resize(count, 3);
  if (count == 0) {
    in.rest();
    return result;
  }
  const std::size_t bound = meshopt_encodeVertexBufferBound(count, record);
  budget.take(bound, 1, what);
  const std::string coded = zstd_decompress(in.rest(), bound, false, in);
  std::string raw(raw_size, '\0');
  if (meshopt_decodeVertexBuffer(raw.data(), count, record,
                                 reinterpret_cast<const unsigned char*>(coded.data()), coded.size()) != 0)
    in.fail("malformed meshopt vertex stream");
  ByteReader values(raw, in.name(), what);
  for (Index i = 0; i < static_cast<Index>(count); ++i)
    for (int k = 0; k < 3; ++k) {
      double v = 0;
      if (precision == 8) {
        v = values.f64();
      } else {
        const float f = values.f32();
        v = digits > 0 && std::isfinite(f) ? float_as_decimal(f, digits) : static_cast<double>(f);
      }
      if (!std::isfinite(v)) in.fail("non-finite coordinate at point " + std::to_string(i));
      result.V(i, k) = v;
    }
  return result;
}

}  // namespace

std::string encode_point_block(const Eigen::MatrixXd& V, int level, const Eigen::MatrixXi* F) {
  const int digits = float32_digits(V);
  const bool single = digits >= 0;
  const std::size_t record = single ? 12 : 24;
  ByteWriter raw;
  for (Index i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      if (single)
        raw.f32(static_cast<float>(V(i, k)));
      else
        raw.f64(V(i, k));
    }
  const auto count = static_cast<std::size_t>(V.rows());
  std::string coded(meshopt_encodeVertexBufferBound(count, record), '\0');
  const std::size_t n = meshopt_encodeVertexBuffer(reinterpret_cast<unsigned char*>(coded.data()),
                                                   coded.size(), raw.str().data(), count, record);
  if (n == 0 && count > 0) throw Error("meshopt vertex encoding failed");
  coded.resize(n);
  ByteWriter out;
  out.u32(static_cast<std::uint32_t>(count));
  out.u8(static_cast<std::uint8_t>(single ? 4 : 8));
  std::string payload = zstd_compress(coded, level);
  std::uint8_t codec = kPointsMeshopt;
  if (F != nullptr && digits >= 0 && F->rows() > 0) {
    std::string decimal = encode_points_decimal(V, digits, *F, level);
    if (!decimal.empty() && decimal.size() < payload.size()) {
      payload = std::move(decimal);
      codec = kPointsDecimal;
    }
  }
  out.u8(codec);
  out.u8(static_cast<std::uint8_t>(std::max(digits, 0)));
  out.u8(0);
  out.bytes(payload);
  return std::move(out.str());
}

DecodedPoints decode_point_block(std::string_view bytes, const std::string& name, const std::string& what,
                                 DecodeBudget& budget, const Eigen::MatrixXi* F) {
  ByteReader in(bytes, name, what);
  const std::uint32_t count = in.u32();
  const std::uint8_t precision = in.u8();
  const std::uint8_t codec = in.u8();
  const std::uint8_t digits = in.u8();
  if (in.u8() != 0) in.fail("reserved field is not zero");
  if (precision != 4 && precision != 8) in.fail("unknown precision " + std::to_string(precision));
  if (codec != kPointsMeshopt && !(codec == kPointsDecimal && F != nullptr))
    in.fail("unknown point codec " + std::to_string(codec));
  if (digits > 9 || (precision == 8 && digits != 0)) in.fail("bad decimal digits " + std::to_string(digits));
  if (codec == kPointsDecimal) {
    if (precision != 4) in.fail("decimal point codec needs precision 4");
    return decode_decimal(in, count, digits, *F, budget, what);
  }
  return decode_meshopt(in, count, precision, digits, budget, what);
}

}  // namespace cager::internal
