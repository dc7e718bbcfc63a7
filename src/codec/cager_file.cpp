#include <cager/codec/cager_file.hpp>

#include <cager/coordinates/harmonic.hpp>
#include <cager/errors.hpp>
#include <cager/mesh.hpp>

#include "internal/atomic_file.hpp"

#include <meshoptimizer.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <optional>

namespace cager {
namespace {

// ---------------------------------------------------------------------------
// Constants of the format (docs/file_format.md).

constexpr std::array<char, 8> kMagic = {'\x89', 'C', 'A', 'G', 'E', 'R', '\r', '\n'};
constexpr std::uint16_t kVersionMajor = 1;
constexpr std::uint16_t kVersionMinor = 1;  // 1.1: FRAM row steps, PNTS decimal ranks
constexpr std::size_t kHeaderSize = 32;
constexpr std::size_t kTableEntrySize = 24;
constexpr std::uint32_t kMaxSections = 64;

constexpr std::uint8_t kPointsMeshopt = 1;  // meshopt vertex codec, then zstd
constexpr std::uint8_t kPointsDecimal = 2;  // decimal ranks predicted from mesh neighbours (1.1), then zstd
constexpr int kExponentBias = 46;           // decimal exponents of ranks: [-46, 38] (float32 spans [-45, 38])
constexpr std::uint8_t kFacesZstd = 0;      // int32 LE indices, then zstd
constexpr std::uint8_t kFacesMeshopt = 1;   // meshopt index codec + rotations, then zstd

constexpr std::uint8_t kPredictSecondOrder = 1;
constexpr std::uint8_t kPredictNeighbours = 2;
constexpr std::uint8_t kRowSteps = 4;  // per-row step shifts follow the block parameters
constexpr std::uint8_t kPredictorCount = 8;
constexpr int kMaxRowShift = 16;  // a row's step is at most 2^16 times its block's

using Tag = std::array<char, 4>;
constexpr Tag kMeta = {'M', 'E', 'T', 'A'};
constexpr Tag kCoor = {'C', 'O', 'O', 'R'};
constexpr Tag kPoints = {'P', 'N', 'T', 'S'};
constexpr Tag kFaces = {'F', 'A', 'C', 'E'};
constexpr Tag kCage = {'C', 'A', 'G', 'E'};
constexpr Tag kFrames = {'F', 'R', 'A', 'M'};

std::string tag_string(const Tag& tag) { return std::string(tag.data(), tag.size()); }

// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as zlib and PNG use.
constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

std::uint32_t crc32_update(std::uint32_t crc, std::string_view bytes) {
  crc = ~crc;
  for (unsigned char b : bytes) crc = kCrcTable[(crc ^ b) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}
std::uint32_t crc32(std::string_view bytes) { return crc32_update(0, bytes); }

// ---------------------------------------------------------------------------
// Little-endian serialisation, independent of the host's byte order.

class ByteWriter {
 public:
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void i32(std::int32_t v) { put(static_cast<std::uint32_t>(v), 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void bytes(std::string_view b) { out_.append(b); }
  /// A u32 length followed by the bytes.
  void block(std::string_view b) {
    u32(static_cast<std::uint32_t>(b.size()));
    bytes(b);
  }
  std::string& str() { return out_; }

 private:
  void put(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
  }
  std::string out_;
};

class ByteReader {
 public:
  ByteReader(std::string_view data, const std::string& name, std::string what)
      : data_(data), name_(name), what_(std::move(what)) {}

  std::uint8_t u8() { return static_cast<std::uint8_t>(get(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get(4)); }
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  std::uint64_t u64() { return get(8); }
  float f32() { return std::bit_cast<float>(u32()); }
  double f64() { return std::bit_cast<double>(u64()); }
  std::string_view bytes(std::size_t n) {
    need(n);
    std::string_view b = data_.substr(pos_, n);
    pos_ += n;
    return b;
  }
  std::string_view block() { return bytes(u32()); }
  std::string_view rest() { return bytes(data_.size() - pos_); }
  std::size_t remaining() const { return data_.size() - pos_; }
  void expect_end() const {
    if (pos_ != data_.size()) fail(std::to_string(data_.size() - pos_) + " unexpected trailing bytes");
  }
  [[noreturn]] void fail(const std::string& why) const { throw FormatError(name_, what_ + ": " + why); }

 private:
  void need(std::size_t n) const {
    if (n > data_.size() - pos_) fail("truncated (needs " + std::to_string(n) + " more bytes, has " +
                                      std::to_string(data_.size() - pos_) + ")");
  }
  std::uint64_t get(int n) {
    need(static_cast<std::size_t>(n));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(data_[pos_ + i])) << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  std::string_view data_;
  std::size_t pos_ = 0;
  const std::string& name_;
  std::string what_;
};

/// What the decoder may still allocate; every allocation sized by the file
/// goes through take() first, so a lying count fails instead of allocating.
class DecodeBudget {
 public:
  DecodeBudget(std::size_t bytes, const std::string& name) : left_(bytes), name_(name) {}
  /// count * unit bytes, checked for overflow and against the budget.
  std::size_t take(std::uint64_t count, std::uint64_t unit, const std::string& what) {
    if (unit != 0 && count > left_ / unit)
      throw FormatError(name_, what + ": claims " + std::to_string(count) + " elements of " +
                                   std::to_string(unit) + " bytes, more than the decoder allows");
    left_ -= static_cast<std::size_t>(count * unit);
    return static_cast<std::size_t>(count * unit);
  }
  /// The product of `counts` times unit bytes, each partial product checked
  /// against the budget (so the product never overflows).
  std::size_t take(std::initializer_list<std::uint64_t> counts, std::uint64_t unit, const std::string& what) {
    std::string claim;
    for (std::uint64_t c : counts) claim += (claim.empty() ? "" : " x ") + std::to_string(c);
    std::uint64_t total = unit;
    for (std::uint64_t c : counts) {
      if (c != 0 && total > left_ / c)
        throw FormatError(name_, what + ": claims " + claim + " elements of " + std::to_string(unit) +
                                     " bytes, more than the decoder allows");
      total *= c;
    }
    if (total > left_)
      throw FormatError(name_, what + ": claims " + claim + " elements of " + std::to_string(unit) +
                                   " bytes, more than the decoder allows");
    left_ -= static_cast<std::size_t>(total);
    return static_cast<std::size_t>(total);
  }

 private:
  std::size_t left_;
  const std::string& name_;
};

// ---------------------------------------------------------------------------
// zstd

std::string zstd_compress(std::string_view src, int level) {
  std::string out(ZSTD_compressBound(src.size()), '\0');
  const std::size_t n = ZSTD_compress(out.data(), out.size(), src.data(), src.size(), level);
  if (ZSTD_isError(n)) throw Error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

/// Decompresses one zstd frame whose declared content size must be `expected`
/// (or at most `expected` when `exact` is false), checked before allocating.
std::string zstd_decompress(std::string_view src, std::size_t expected, bool exact,
                            const ByteReader& where) {
  const unsigned long long declared = ZSTD_getFrameContentSize(src.data(), src.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR) where.fail("not a zstd frame");
  if (declared == ZSTD_CONTENTSIZE_UNKNOWN) where.fail("zstd frame without a content size");
  if (exact ? declared != expected : declared > expected)
    where.fail("zstd frame declares " + std::to_string(declared) + " bytes, expected " +
               (exact ? "" : "at most ") + std::to_string(expected));
  const std::size_t frame = ZSTD_findFrameCompressedSize(src.data(), src.size());
  if (ZSTD_isError(frame) || frame != src.size()) where.fail("malformed or trailing zstd data");
  std::string out(static_cast<std::size_t>(declared), '\0');
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), src.data(), src.size());
  if (ZSTD_isError(n)) where.fail(std::string("zstd: ") + ZSTD_getErrorName(n));
  if (n != out.size()) where.fail("zstd frame shorter than declared");
  return out;
}

// ---------------------------------------------------------------------------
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

/// For each point, its mesh neighbours with a smaller index (CSR: offsets n + 1).
struct EarlierNeighbours {
  std::vector<std::uint32_t> offsets, list;
};
EarlierNeighbours earlier_mesh_neighbours(Index n, const Eigen::MatrixXi& F) {
  const Eigen::MatrixXi E = F.rows() > 0 ? edges(F) : Eigen::MatrixXi(0, 2);
  // A triangle with a repeated vertex (f 1 1 2) yields the edge (i, i): a
  // point is not its own earlier neighbour (the decoder has not decoded it
  // when it predicts it), so such edges are dropped.
  auto earlier = [&](Index e) { return E(e, 0) < E(e, 1); };
  EarlierNeighbours nb;
  nb.offsets.assign(static_cast<std::size_t>(n) + 1, 0);
  for (Index e = 0; e < E.rows(); ++e)
    if (earlier(e)) ++nb.offsets[static_cast<std::size_t>(E(e, 1)) + 1];
  for (std::size_t i = 1; i < nb.offsets.size(); ++i) nb.offsets[i] += nb.offsets[i - 1];
  nb.list.resize(nb.offsets.back());
  std::vector<std::uint32_t> fill(nb.offsets.begin(), nb.offsets.end() - 1);
  for (Index e = 0; e < E.rows(); ++e)
    if (earlier(e)) nb.list[fill[static_cast<std::size_t>(E(e, 1))]++] = static_cast<std::uint32_t>(E(e, 0));
  return nb;
}

/// Prediction of point i's rank on one axis (`axis` holds the ranks of the
/// points before i): the rounded mean of its earlier neighbours, else the
/// previous point, else 0. In 128 bits: a point may have any number of neighbours.
// Exact sums of any number of 64-bit ranks (GCC and Clang).
__extension__ typedef __int128 Int128;

std::int64_t predict_rank(const std::int64_t* axis, const EarlierNeighbours& nb, std::size_t i) {
  const std::uint32_t begin = nb.offsets[i], end = nb.offsets[i + 1];
  if (begin == end) return i > 0 ? axis[i - 1] : 0;
  Int128 sum = 0;
  for (std::uint32_t k = begin; k < end; ++k) sum += axis[nb.list[k]];
  const Int128 c = end - begin;
  const Int128 r = sum >= 0 ? (2 * sum + c) / (2 * c) : -((-2 * sum + c) / (2 * c));
  return static_cast<std::int64_t>(r);
}

std::uint64_t zigzag64(std::int64_t r) {
  return (static_cast<std::uint64_t>(r) << 1) ^ static_cast<std::uint64_t>(r >> 63);
}
std::int64_t unzigzag64(std::uint64_t z) {
  return static_cast<std::int64_t>(z >> 1) ^ -static_cast<std::int64_t>(z & 1u);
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
  const EarlierNeighbours nb = earlier_mesh_neighbours(V.rows(), F);
  std::vector<std::uint64_t> z(3 * n);
  std::uint64_t top = 0;
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < n; ++i) {
      z[k * n + i] = zigzag64(ranks[k * n + i] - predict_rank(ranks.data() + k * n, nb, i));
      top = std::max(top, z[k * n + i]);
    }
  int planes = 1;
  while (planes < 8 && (top >> (8 * planes)) != 0) ++planes;
  std::string raw(static_cast<std::size_t>(planes) * z.size(), '\0');
  for (int b = 0; b < planes; ++b)
    for (std::size_t i = 0; i < z.size(); ++i) raw[b * z.size() + i] = static_cast<char>((z[i] >> (8 * b)) & 0xFF);
  std::string out;
  out += static_cast<char>(as_float ? 1 : 0);
  out += static_cast<char>(digits);
  out += static_cast<char>(planes);
  out += zstd_compress(raw, level);
  return out;
}

/// `F`: the mesh's triangles, for the decimal codec (null: the meshopt codec only).
std::string encode_points(const Eigen::MatrixXd& V, int level, const Eigen::MatrixXi* F = nullptr) {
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

struct DecodedPoints {
  Eigen::MatrixXd V;
  int precision = 0;
  int digits = 0;
  std::uint8_t codec = 0;
};

/// `F`: the mesh's (decoded, checked) triangles where the decimal codec is allowed.
DecodedPoints decode_points(std::string_view bytes, const std::string& name, const std::string& what,
                            DecodeBudget& budget, const Eigen::MatrixXi* F = nullptr) {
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
    budget.take(static_cast<std::uint64_t>(F->rows()), 3 * 2 * (sizeof(std::pair<int, int>) + sizeof(int)), what);
    budget.take(count, sizeof(std::uint32_t), what);
    const std::string raw = zstd_decompress(in.rest(), raw_size, true, in);
    const auto* z = reinterpret_cast<const unsigned char*>(raw.data());
    const EarlierNeighbours nb = earlier_mesh_neighbours(count, *F);
    std::vector<std::int64_t> ranks(values);
    DecodedPoints result;
    result.precision = precision;
    result.digits = digits;
    result.codec = codec;
    result.V.resize(count, 3);
    for (int k = 0; k < 3; ++k)
      for (std::size_t i = 0; i < count; ++i) {
        std::uint64_t r = 0;
        const std::size_t at = k * static_cast<std::size_t>(count) + i;
        for (int b = 0; b < planes; ++b) r |= static_cast<std::uint64_t>(z[b * values + at]) << (8 * b);
        const Int128 rank = static_cast<Int128>(predict_rank(ranks.data() + k * count, nb, i)) + unzigzag64(r);
        if (rank > std::numeric_limits<std::int64_t>::max() || rank < std::numeric_limits<std::int64_t>::min())
          in.fail("decimal rank out of range at point " + std::to_string(i));
        ranks[at] = static_cast<std::int64_t>(rank);
        const std::optional<double> v = rank_value(ranks[at], rank_digits, mode == 1);
        if (!v) in.fail("decimal rank out of range at point " + std::to_string(i));
        result.V(static_cast<Index>(i), k) = *v;
      }
    return result;
  }
  const std::size_t record = 3u * precision;
  const std::size_t raw_size = budget.take(count, record, what);
  budget.take(count, 3 * sizeof(double), what);
  DecodedPoints result;
  result.precision = precision;
  result.digits = digits;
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
  ByteReader values(raw, name, what);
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

// ---------------------------------------------------------------------------
// Byte planes: 32-bit values stored least significant byte first, plane by
// plane, so zstd sees the mostly-zero high bytes as long runs.

std::uint32_t zigzag(std::int64_t r) { return static_cast<std::uint32_t>((r << 1) ^ (r >> 63)); }
std::int64_t unzigzag(std::uint32_t z) { return static_cast<std::int64_t>(z >> 1) ^ -static_cast<std::int64_t>(z & 1u); }

std::string to_planes(const std::vector<std::uint32_t>& z, std::uint8_t& planes) {
  std::uint32_t largest = 0;
  for (std::uint32_t v : z) largest = std::max(largest, v);
  planes = 1;
  while (planes < 4 && (largest >> (8 * planes)) != 0) ++planes;
  std::string out(z.size() * planes, '\0');
  for (std::size_t i = 0; i < z.size(); ++i)
    for (int b = 0; b < planes; ++b) out[b * z.size() + i] = static_cast<char>((z[i] >> (8 * b)) & 0xFFu);
  return out;
}

std::uint32_t from_planes(std::string_view bytes, std::size_t count, int planes, std::size_t i) {
  std::uint32_t v = 0;
  for (int b = 0; b < planes; ++b)
    v |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[b * count + i])) << (8 * b);
  return v;
}

// ---------------------------------------------------------------------------
// Faces block: u32 count, u8 codec, u8 parameter, u16 0, then
//   codec 0 (parameter: byte planes, 1 to 4): zstd frame of the byte planes
//            of the zigzagged differences between each index and the same
//            corner of the previous triangle;
//   codec 1 (parameter: has rotations, 0 or 1): u32 length + zstd frame of
//            the meshopt index stream, then (when rotations) a zstd frame of
//            count rotation bytes.
// meshopt's index codec may rotate the corners of a triangle (never its
// winding, never the triangle order); the rotations restore the exact faces.
// The encoder keeps whichever codec is smaller for the mesh at hand: meshopt
// wins on cache-ordered triangles, the corner differences on scan orders.

std::uint32_t rotated(const std::uint32_t* tri, int corner, int r) { return tri[(corner + r) % 3]; }

std::string encode_faces_meshopt(const std::vector<std::uint32_t>& indices, Index vertex_count, int level) {
  const std::size_t count = indices.size() / 3;
  std::string coded(meshopt_encodeIndexBufferBound(indices.size(), static_cast<std::size_t>(vertex_count)), '\0');
  const std::size_t n = meshopt_encodeIndexBuffer(reinterpret_cast<unsigned char*>(coded.data()), coded.size(),
                                                  indices.data(), indices.size());
  std::vector<std::uint32_t> decoded(indices.size());
  if (n == 0 || meshopt_decodeIndexBuffer(decoded.data(), decoded.size(), sizeof(std::uint32_t),
                                          reinterpret_cast<const unsigned char*>(coded.data()), n) != 0)
    return {};
  std::string rotations(count, '\0');
  bool any_rotation = false;
  for (std::size_t t = 0; t < count; ++t) {
    int found = -1;
    for (int r = 0; r < 3 && found < 0; ++r) {
      bool same = true;
      for (int c = 0; c < 3; ++c) same = same && decoded[3 * t + c] == rotated(&indices[3 * t], c, r);
      if (same) found = r;
    }
    if (found < 0) return {};  // not a rotation of the input: unusable here
    rotations[t] = static_cast<char>(found);
    any_rotation = any_rotation || found > 0;
  }
  coded.resize(n);
  ByteWriter out;
  out.u32(static_cast<std::uint32_t>(count));
  out.u8(kFacesMeshopt);
  out.u8(any_rotation ? 1 : 0);
  out.u16(0);
  out.block(zstd_compress(coded, level));
  if (any_rotation) out.bytes(zstd_compress(rotations, level));
  return std::move(out.str());
}

std::string encode_faces(const Eigen::MatrixXi& F, int level, Index vertex_count) {
  const auto count = static_cast<std::size_t>(F.rows());
  std::vector<std::uint32_t> indices(3 * count);
  for (std::size_t t = 0; t < count; ++t)
    for (int c = 0; c < 3; ++c) indices[3 * t + c] = static_cast<std::uint32_t>(F(static_cast<Index>(t), c));

  std::vector<std::uint32_t> z(indices.size());
  for (std::size_t i = 0; i < z.size(); ++i)
    z[i] = zigzag(static_cast<std::int64_t>(indices[i]) - (i >= 3 ? static_cast<std::int64_t>(indices[i - 3]) : 0));
  std::uint8_t planes = 1;
  const std::string deltas = zstd_compress(to_planes(z, planes), level);
  ByteWriter out;
  out.u32(static_cast<std::uint32_t>(count));
  out.u8(kFacesZstd);
  out.u8(planes);
  out.u16(0);
  out.bytes(deltas);
  if (count > 0) {
    std::string meshopt = encode_faces_meshopt(indices, vertex_count, level);
    if (!meshopt.empty() && meshopt.size() < out.str().size()) return meshopt;
  }
  return std::move(out.str());
}

Eigen::MatrixXi decode_faces(std::string_view bytes, Index vertex_count, const std::string& name,
                             const std::string& what, DecodeBudget& budget) {
  ByteReader in(bytes, name, what);
  const std::uint32_t count = in.u32();
  const std::uint8_t codec = in.u8();
  const std::uint8_t parameter = in.u8();
  if (in.u16() != 0) in.fail("reserved field is not zero");
  if (codec != kFacesZstd && codec != kFacesMeshopt) in.fail("unknown face codec " + std::to_string(codec));
  if (codec == kFacesZstd && (parameter < 1 || parameter > 4)) in.fail("bad byte-plane count");
  if (codec == kFacesMeshopt && parameter > 1) in.fail("bad rotation flag");
  const bool has_rotations = codec == kFacesMeshopt && parameter == 1;
  budget.take(count, 3 * sizeof(std::uint32_t), what);
  budget.take(count, 3 * sizeof(int), what);
  Eigen::MatrixXi F(count, 3);
  std::vector<std::uint32_t> indices(3 * static_cast<std::size_t>(count));
  if (codec == kFacesZstd) {
    const std::size_t plane_bytes = budget.take(indices.size(), parameter, what);
    const std::string z = zstd_decompress(in.rest(), plane_bytes, true, in);
    for (std::size_t i = 0; i < indices.size(); ++i) {
      const std::int64_t v = (i >= 3 ? static_cast<std::int64_t>(indices[i - 3]) : 0) +
                             unzigzag(from_planes(z, indices.size(), parameter, i));
      if (v < 0 || v >= vertex_count)
        in.fail("triangle " + std::to_string(i / 3) + " references vertex " + std::to_string(v) + " of " +
                std::to_string(vertex_count));
      indices[i] = static_cast<std::uint32_t>(v);
    }
  } else {
    if (count == 0) in.fail("meshopt codec for an empty face list");
    const std::size_t bound = meshopt_encodeIndexBufferBound(indices.size(), static_cast<std::size_t>(vertex_count));
    budget.take(bound, 1, what);
    const std::string coded = zstd_decompress(in.block(), bound, false, in);
    if (meshopt_decodeIndexBuffer(indices.data(), indices.size(), sizeof(std::uint32_t),
                                  reinterpret_cast<const unsigned char*>(coded.data()), coded.size()) != 0)
      in.fail("malformed meshopt index stream");
    if (has_rotations) {
      budget.take(count, 1, what);
      const std::string rotations = zstd_decompress(in.rest(), count, true, in);
      for (std::size_t t = 0; t < count; ++t) {
        const auto r = static_cast<unsigned char>(rotations[t]);
        if (r > 2) in.fail("bad rotation " + std::to_string(r) + " of triangle " + std::to_string(t));
        const std::array<std::uint32_t, 3> d = {indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]};
        // decoded corner c is original corner (c + r) % 3
        for (int c = 0; c < 3; ++c) indices[3 * t + (c + r) % 3] = d[c];
      }
    }
  }
  in.expect_end();
  for (std::size_t t = 0; t < count; ++t)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t i = indices[3 * t + c];
      if (i >= static_cast<std::uint64_t>(vertex_count))
        in.fail("triangle " + std::to_string(t) + " references vertex " + std::to_string(i) + " of " +
                std::to_string(vertex_count));
      F(static_cast<Index>(t), c) = static_cast<int>(i);
    }
  return F;
}

// ---------------------------------------------------------------------------
// Quantisation and prediction of the cage unknowns.

/// A block of rows quantised with one cubic step: x = lo[k] + q * step.
struct QuantBlock {
  Index begin = 0, end = 0;
  std::array<double, 3> lo = {0, 0, 0};
  double step = 1.0;
};

std::int64_t max_level(int bits) { return (std::int64_t{1} << bits) - 1; }

QuantBlock make_block(const Eigen::MatrixXd& cages, Index begin, Index end, std::int64_t levels) {
  QuantBlock b;
  b.begin = begin;
  b.end = end;
  if (end <= begin || cages.cols() == 0) return b;
  double range = 0;
  for (int k = 0; k < 3; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (Index t = 0; 3 * t < cages.cols(); ++t) {
      const auto column = cages.col(3 * t + k).segment(begin, end - begin);
      lo = std::min(lo, column.minCoeff());
      hi = std::max(hi, column.maxCoeff());
    }
    b.lo[k] = lo;
    range = std::max(range, hi - lo);
  }
  b.step = range > 0 ? range / static_cast<double>(levels) : 1.0;
  if (!std::isfinite(b.step) || b.step <= 0)
    throw InvalidInputError("cages: range too large to quantise");
  return b;
}

/// `levels` intervals per block: at most max_level(bits), 0 for that many.
std::int64_t interval_count(int bits, std::int64_t levels) { return levels > 0 ? levels : max_level(bits); }

std::vector<QuantBlock> make_blocks(const Eigen::MatrixXd& cages, Index split, int bits, std::int64_t levels) {
  const std::int64_t n = interval_count(bits, levels);
  return {make_block(cages, 0, std::min(split, cages.rows()), n),
          make_block(cages, std::min(split, cages.rows()), cages.rows(), n)};
}

/// Quantised levels, laid out [axis][frame][row].
/// Step of row j: its block's step times 2^shift(j) (shifts empty: all 0).
double row_step(const QuantBlock& b, const std::vector<int>& shifts, Index j) {
  return shifts.empty() ? b.step : std::ldexp(b.step, shifts[static_cast<std::size_t>(j)]);
}

std::vector<std::int32_t> quantise(const Eigen::MatrixXd& cages, const std::vector<QuantBlock>& blocks,
                                   int bits, const std::vector<int>& shifts) {
  const Index m = cages.rows(), T = cages.cols() / 3;
  std::vector<std::int32_t> q(static_cast<std::size_t>(m * T * 3));
  for (const QuantBlock& b : blocks)
    for (int k = 0; k < 3; ++k)
      for (Index t = 0; t < T; ++t)
        for (Index j = b.begin; j < b.end; ++j) {
          const double level = std::round((cages(j, 3 * t + k) - b.lo[k]) / row_step(b, shifts, j));
          q[static_cast<std::size_t>((k * T + t) * m + j)] =
              static_cast<std::int32_t>(std::clamp(level, 0.0, static_cast<double>(max_level(bits))));
        }
  return q;
}

Eigen::MatrixXd dequantise(const std::vector<std::int32_t>& q, Index m, Index T,
                           const std::vector<QuantBlock>& blocks, const std::vector<int>& shifts) {
  Eigen::MatrixXd cages(m, 3 * T);
  for (const QuantBlock& b : blocks)
    for (int k = 0; k < 3; ++k)
      for (Index t = 0; t < T; ++t)
        for (Index j = b.begin; j < b.end; ++j)
          cages(j, 3 * t + k) =
              b.lo[k] + static_cast<double>(q[static_cast<std::size_t>((k * T + t) * m + j)]) * row_step(b, shifts, j);
  return cages;
}

/// For each row, the cage-connected rows before it (rows >= #V have none).
std::vector<std::vector<Index>> earlier_neighbours(Index m, const Eigen::MatrixXi& CF) {
  std::vector<std::vector<Index>> nbrs(static_cast<std::size_t>(m));
  for (Index f = 0; f < CF.rows(); ++f)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const Index i = CF(f, a), j = CF(f, b);
        if (j < i && i < m) nbrs[static_cast<std::size_t>(i)].push_back(j);
      }
  for (auto& list : nbrs) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return nbrs;
}

/// round(s / c) for c > 0, halves away from zero, in exact integer arithmetic
/// (encoder and decoder must agree to the bit).
std::int64_t round_div(std::int64_t s, std::int64_t c) {
  return s >= 0 ? (2 * s + c) / (2 * c) : -((-2 * s + c) / (2 * c));
}

/// The prediction shared by encoder and decoder. `q` holds every level of
/// frames before t and of rows before j in frame t (same axis). With row
/// steps, a level of row u counts 2^(shift(u) - shift(j)) levels of row j.
class Predictor {
 public:
  Predictor(std::uint8_t kind, Index m, const std::vector<std::vector<Index>>& nbrs,
            const std::vector<int>& shifts)
      : second_(kind & kPredictSecondOrder), spatial_(kind & kPredictNeighbours), m_(m), nbrs_(nbrs),
        shifts_(shifts) {}

  /// `axis` points at the [frame][row] levels of one axis.
  std::int64_t operator()(const std::int32_t* axis, Index t, Index j) const {
    const auto& list = nbrs_[static_cast<std::size_t>(j)];
    const bool spatial = spatial_ && !list.empty();
    if (t == 0) {
      if (spatial) {
        std::int64_t s = 0;
        for (Index u : list) s += axis[u] * scale(u);
        return round_div(s, static_cast<std::int64_t>(list.size()) * scale(j));
      }
      return j > 0 ? round_div(axis[j - 1] * scale(j - 1), scale(j)) : 0;
    }
    std::int64_t p = temporal(axis, t, j);
    if (spatial) {
      std::int64_t s = 0;
      for (Index u : list) s += (axis[t * m_ + u] - temporal(axis, t, u)) * scale(u);
      p += round_div(s, static_cast<std::int64_t>(list.size()) * scale(j));
    }
    return p;
  }

 private:
  std::int64_t temporal(const std::int32_t* axis, Index t, Index j) const {
    const std::int64_t a = axis[(t - 1) * m_ + j];
    if (!second_ || t == 1) return a;
    return 2 * a - axis[(t - 2) * m_ + j];
  }
  std::int64_t scale(Index j) const {
    return shifts_.empty() ? 1 : std::int64_t{1} << shifts_[static_cast<std::size_t>(j)];
  }
  bool second_, spatial_;
  Index m_;
  const std::vector<std::vector<Index>>& nbrs_;
  const std::vector<int>& shifts_;
};

std::string predictor_name(std::uint8_t kind) {
  std::string name = (kind & kPredictSecondOrder) ? "second-order temporal" : "first-order temporal";
  if (kind & kPredictNeighbours) name += " + cage neighbours";
  if (kind & kRowSteps) name += ", row steps";
  return name;
}

/// Residuals as `planes` byte planes (least significant first), so zstd sees
/// the mostly-zero high bytes as long runs.
std::string residual_planes(const std::vector<std::int32_t>& q, Index m, Index T, std::uint8_t kind,
                            const std::vector<std::vector<Index>>& nbrs, const std::vector<int>& shifts,
                            std::uint8_t& planes) {
  const Predictor predict(kind, m, nbrs, shifts);
  std::vector<std::uint32_t> z(q.size());
  for (int k = 0; k < 3; ++k) {
    const std::int32_t* axis = q.data() + static_cast<std::size_t>(k * T * m);
    for (Index t = 0; t < T; ++t)
      for (Index j = 0; j < m; ++j) {
        const std::size_t i = static_cast<std::size_t>((k * T + t) * m + j);
        z[i] = zigzag(q[i] - predict(axis, t, j));
      }
  }
  return to_planes(z, planes);
}

// ---------------------------------------------------------------------------
// Validation of what is packed.

void check_faces(const Eigen::MatrixXi& F, Index vertex_count, const std::string& what) {
  if (F.cols() != 3 && F.size() != 0) throw InvalidInputError(what + ": faces must be #F by 3");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= vertex_count))
    throw InvalidInputError(what + ": face index out of range [0, " + std::to_string(vertex_count) + ")");
  if (F.rows() > std::numeric_limits<std::uint32_t>::max())
    throw InvalidInputError(what + ": too many faces");
}

void check_points(const Eigen::MatrixXd& V, const std::string& what) {
  if (V.cols() != 3) throw InvalidInputError(what + ": must be n by 3");
  if (!V.allFinite()) throw InvalidInputError(what + ": non-finite coordinate");
  if (V.rows() > std::numeric_limits<std::uint32_t>::max() / 24)
    throw InvalidInputError(what + ": too many points");
}

Index frame_rows(const CagerArchive& a) { return a.cages.rows(); }

void check_archive(const CagerArchive& a, const PackOptions& options) {
  check_points(a.reference_points, "reference points");
  if (a.reference_points.rows() == 0) throw InvalidInputError("reference points: empty");
  check_faces(a.reference_faces, a.reference_points.rows(), "reference mesh");
  check_points(a.cage_vertices, "cage");
  if (a.cage_vertices.rows() < 4 || a.cage_faces.rows() < 4)
    throw InvalidInputError("cage: needs at least 4 vertices and 4 faces");
  check_faces(a.cage_faces, a.cage_vertices.rows(), "cage");
  const Index nv = a.cage_vertices.rows(), nt = a.cage_faces.rows();
  const Index m = frame_rows(a);
  const bool green = a.coordinates == CoordinateSystem::green;
  if (!(m == nv || (green && m == nv + nt)))
    throw InvalidInputError("cages: " + std::to_string(m) + " rows, expected " + std::to_string(nv) +
                            (green ? " or " + std::to_string(nv + nt) : std::string()));
  if (a.cages.cols() == 0 || a.cages.cols() % 3 != 0)
    throw InvalidInputError("cages: must be m by 3T with T >= 1");
  if (!a.cages.allFinite()) throw InvalidInputError("cages: non-finite value");
  const Index T = a.cages.cols() / 3;
  if (static_cast<std::uint64_t>(m) * static_cast<std::uint64_t>(T) > (std::uint64_t{1} << 31))
    throw InvalidInputError("cages: too many values");
  if (a.reference_frame < 0 || a.reference_frame >= T)
    throw InvalidInputError("reference frame " + std::to_string(a.reference_frame) + " outside [0, " +
                            std::to_string(T) + ")");
  if (!std::isfinite(a.fps) || a.fps <= 0) throw InvalidInputError("fps must be positive and finite");
  if (!std::isfinite(a.start_frame)) throw InvalidInputError("start frame must be finite");
  if (a.hc_resolution < 1) throw InvalidInputError("hc_resolution must be >= 1");
  if (a.coordinates == CoordinateSystem::harmonic) {
    const Eigen::Vector3i grid = harmonic_grid_size(a.cage_vertices, a.hc_resolution);
    const std::uint64_t nodes = std::uint64_t(grid(0)) * std::uint64_t(grid(1)) * std::uint64_t(grid(2));
    if (nodes > UnpackOptions{}.max_hc_grid_nodes)
      throw InvalidInputError("harmonic coordinates at resolution " + std::to_string(a.hc_resolution) +
                              " need a grid of " + std::to_string(nodes) + " nodes for this cage, more than a "
                              "decoder allows (" + std::to_string(UnpackOptions{}.max_hc_grid_nodes) + ")");
  }
  if (options.bits < 2 || options.bits > 24) throw InvalidInputError("bits must be in [2, 24]");
  if (options.levels < 0 || options.levels > max_level(options.bits))
    throw InvalidInputError("levels must be in [1, 2^bits - 1], or 0 for 2^bits - 1");
  if (options.influence.size() != 0 &&
      (options.influence.size() != m || !options.influence.allFinite() || options.influence.minCoeff() < 0))
    throw InvalidInputError("influence: one finite, non-negative value per row of the cages expected");
  if (options.zstd_level < 1 || options.zstd_level > 22)
    throw InvalidInputError("zstd level must be in [1, 22]");
}

std::uint32_t system_code(CoordinateSystem s) {
  switch (s) {
    case CoordinateSystem::mvc: return 0;
    case CoordinateSystem::green: return 1;
    case CoordinateSystem::harmonic: return 2;
  }
  return 0;
}

// ---------------------------------------------------------------------------
// Sections.

/// Row steps from the influence of each row (PackOptions::influence): the
/// mean squared error a row's quantisation adds to the points grows as its
/// influence squared times its step squared, so for the fewest bits at a
/// given error the step goes as 1 / influence (rounded to a power of two,
/// relative to the most influential row of its block). Empty: no row steps.
std::vector<int> row_shifts(const Eigen::VectorXd& influence, Index split) {
  if (influence.size() == 0) return {};
  const Index m = influence.size();
  std::vector<int> shifts(static_cast<std::size_t>(m), 0);
  bool any = false;
  for (const auto& [begin, end] : {std::pair<Index, Index>{0, std::min(split, m)}, {std::min(split, m), m}}) {
    if (end <= begin) continue;
    const double top = influence.segment(begin, end - begin).maxCoeff();
    if (!(top > 0)) continue;
    for (Index j = begin; j < end; ++j) {
      const double w = influence(j);
      const int s = w > 0 ? static_cast<int>(std::lround(std::log2(top / w))) : kMaxRowShift;
      shifts[static_cast<std::size_t>(j)] = std::clamp(s, 0, kMaxRowShift);
      any = any || shifts[static_cast<std::size_t>(j)] > 0;
    }
  }
  if (!any) return {};
  return shifts;
}

std::string encode_frames(const CagerArchive& a, const PackOptions& options) {
  const Index m = a.cages.rows(), T = a.cages.cols() / 3;
  const Index split = a.cage_vertices.rows();
  const int bits = options.bits;
  const std::vector<QuantBlock> blocks = make_blocks(a.cages, split, bits, options.levels);
  const std::vector<int> shifts = row_shifts(options.influence, split);
  const std::vector<std::int32_t> q = quantise(a.cages, blocks, bits, shifts);
  const auto nbrs = earlier_neighbours(m, a.cage_faces);

  std::string best;
  std::uint8_t best_kind = 0, best_planes = 1;
  const std::uint8_t steps = shifts.empty() ? 0 : kRowSteps;
  for (std::uint8_t kind = 0; kind < kRowSteps; ++kind) {
    std::uint8_t planes = 1;
    std::string coded =
        zstd_compress(residual_planes(q, m, T, kind | steps, nbrs, shifts, planes), options.zstd_level);
    if (best.empty() || coded.size() < best.size()) {
      best = std::move(coded);
      best_kind = kind | steps;
      best_planes = planes;
    }
  }
  ByteWriter out;
  out.u32(static_cast<std::uint32_t>(m));
  out.u32(static_cast<std::uint32_t>(T));
  out.u8(static_cast<std::uint8_t>(bits));
  out.u8(best_kind);
  out.u8(best_planes);
  out.u8(0);
  for (const QuantBlock& b : blocks) {
    for (double lo : b.lo) out.f64(lo);
    out.f64(b.step);
  }
  for (int shift : shifts) out.u8(static_cast<std::uint8_t>(shift));
  out.bytes(best);
  return std::move(out.str());
}

struct DecodedFrames {
  Eigen::MatrixXd cages;
  int bits = 0;
  std::uint8_t predictor = 0;
  std::vector<QuantBlock> blocks;
  std::vector<int> shifts;  ///< per row, empty without row steps
};

DecodedFrames decode_frames(std::string_view bytes, Index split, Index max_rows, Index frames,
                            const Eigen::MatrixXi& CF, const std::string& name, DecodeBudget& budget) {
  ByteReader in(bytes, name, "section FRAM");
  const std::uint32_t m = in.u32();
  const std::uint32_t T = in.u32();
  DecodedFrames out;
  out.bits = in.u8();
  out.predictor = in.u8();
  const std::uint8_t planes = in.u8();
  if (in.u8() != 0) in.fail("reserved field is not zero");
  if (m != split && m != max_rows)
    in.fail(std::to_string(m) + " rows of unknowns, expected " + std::to_string(split) +
            (max_rows != split ? " or " + std::to_string(max_rows) : std::string()));
  if (T != frames) in.fail(std::to_string(T) + " frames, META says " + std::to_string(frames));
  if (out.bits < 2 || out.bits > 24) in.fail("bits " + std::to_string(out.bits) + " outside [2, 24]");
  if (out.predictor >= kPredictorCount) in.fail("unknown predictor " + std::to_string(out.predictor));
  if (planes < 1 || planes > 4) in.fail("bad byte-plane count " + std::to_string(planes));
  out.blocks.resize(2);
  out.blocks[0].end = split;
  out.blocks[1].begin = split;
  out.blocks[1].end = m;
  for (QuantBlock& b : out.blocks) {
    for (double& lo : b.lo) lo = in.f64();
    b.step = in.f64();
    for (double lo : b.lo)
      if (!std::isfinite(lo)) in.fail("non-finite quantisation offset");
    if (!std::isfinite(b.step) || b.step <= 0) in.fail("quantisation step must be positive and finite");
  }
  if (out.predictor & kRowSteps) {
    const std::string_view bytes_of_shifts = in.bytes(m);
    out.shifts.resize(m);
    for (std::uint32_t j = 0; j < m; ++j) {
      out.shifts[j] = static_cast<unsigned char>(bytes_of_shifts[j]);
      if (out.shifts[j] > kMaxRowShift)
        in.fail("row step shift " + std::to_string(out.shifts[j]) + " above " + std::to_string(kMaxRowShift));
    }
  }
  const std::uint64_t values = std::uint64_t{m} * T * 3;
  const std::size_t plane_bytes = budget.take(values, planes, "section FRAM");
  budget.take(values, sizeof(std::int32_t) + sizeof(double), "section FRAM");
  const std::string residuals = zstd_decompress(in.rest(), plane_bytes, true, in);

  const auto nbrs = earlier_neighbours(m, CF);
  const Predictor predict(out.predictor, m, nbrs, out.shifts);
  std::vector<std::int32_t> q(static_cast<std::size_t>(values));
  const std::int64_t top = max_level(out.bits);
  const auto* z = reinterpret_cast<const unsigned char*>(residuals.data());
  for (int k = 0; k < 3; ++k) {
    std::int32_t* axis = q.data() + static_cast<std::size_t>(k) * T * m;
    for (Index t = 0; t < T; ++t)
      for (Index j = 0; j < m; ++j) {
        const std::size_t i = static_cast<std::size_t>((k * T + t) * m + j);
        std::uint32_t r = 0;
        for (int b = 0; b < planes; ++b) r |= static_cast<std::uint32_t>(z[b * values + i]) << (8 * b);
        const std::int64_t level = predict(axis, t, j) + unzigzag(r);
        if (level < 0 || level > top)
          in.fail("decoded level " + std::to_string(level) + " outside [0, " + std::to_string(top) + "]");
        axis[t * m + j] = static_cast<std::int32_t>(level);
      }
  }
  out.cages = dequantise(q, m, T, out.blocks, out.shifts);
  if (!out.cages.allFinite()) in.fail("quantisation parameters overflow");
  return out;
}

struct TableEntry {
  Tag tag{};
  std::uint32_t crc = 0;
  std::uint64_t offset = 0, size = 0;
};

struct Parsed {
  CagerArchive archive;
  CagerInfo info;
};

Parsed parse(std::string_view bytes, const std::string& name, const UnpackOptions& options) {
  ByteReader header(bytes, name, "header");
  if (bytes.size() < kMagic.size() || std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0)
    header.fail("not a .cager file (bad magic)");
  header.bytes(kMagic.size());
  Parsed p;
  CagerInfo& info = p.info;
  info.version_major = header.u16();
  info.version_minor = header.u16();
  if (info.version_major != kVersionMajor)
    header.fail("unsupported version " + std::to_string(info.version_major) + "." +
                std::to_string(info.version_minor) + " (this decoder reads " + std::to_string(kVersionMajor) +
                ".x)");
  const std::uint32_t count = header.u32();
  info.file_size = header.u64();
  const std::uint32_t reserved = header.u32();
  const std::uint32_t header_crc = header.u32();
  if (info.file_size != bytes.size())
    header.fail("file is " + std::to_string(bytes.size()) + " bytes, header says " +
                std::to_string(info.file_size) + " (truncated or extended)");
  if (reserved != 0) header.fail("reserved field is not zero");
  if (count == 0 || count > kMaxSections) header.fail("bad section count " + std::to_string(count));
  ByteReader table(bytes.substr(kHeaderSize), name, "section table");
  const std::string_view table_bytes = table.bytes(count * kTableEntrySize);
  if (options.verify_checksums &&
      crc32_update(crc32(bytes.substr(0, kHeaderSize - 4)), table_bytes) != header_crc)
    header.fail("header checksum mismatch (corrupted file)");

  std::vector<TableEntry> entries(count);
  std::uint64_t expected_offset = kHeaderSize + count * kTableEntrySize;
  ByteReader rows(table_bytes, name, "section table");
  for (TableEntry& e : entries) {
    const std::string_view tag = rows.bytes(4);
    std::copy(tag.begin(), tag.end(), e.tag.begin());
    e.crc = rows.u32();
    e.offset = rows.u64();
    e.size = rows.u64();
    const std::string label = "section " + tag_string(e.tag);
    if (e.offset != expected_offset) rows.fail(label + " at offset " + std::to_string(e.offset) +
                                               ", expected " + std::to_string(expected_offset));
    if (e.size > bytes.size() - std::min<std::uint64_t>(e.offset, bytes.size()))
      rows.fail(label + " runs past the end of the file");
    expected_offset = e.offset + e.size;
    if (options.verify_checksums && crc32(bytes.substr(e.offset, e.size)) != e.crc)
      rows.fail(label + " checksum mismatch (corrupted file)");
    info.sections.push_back({tag_string(e.tag), e.offset, e.size, e.crc});
  }
  if (expected_offset != bytes.size()) rows.fail("sections do not cover the file");

  auto find = [&](const Tag& tag) -> std::string_view {
    std::optional<std::string_view> found;
    for (const TableEntry& e : entries)
      if (e.tag == tag) {
        if (found) throw FormatError(name, "section " + tag_string(tag) + " appears twice");
        found = bytes.substr(e.offset, e.size);
      }
    if (!found) throw FormatError(name, "missing section " + tag_string(tag));
    return *found;
  };

  DecodeBudget budget(options.max_decoded_bytes, name);
  CagerArchive& a = p.archive;

  ByteReader meta(find(kMeta), name, "section META");
  const std::uint32_t frames = meta.u32();
  if (meta.u32() != 0) meta.fail("reserved field is not zero");
  a.fps = meta.f64();
  a.start_frame = meta.f64();
  meta.expect_end();
  if (frames == 0) meta.fail("no frames");
  if (!std::isfinite(a.fps) || a.fps <= 0) meta.fail("fps must be positive and finite");
  if (!std::isfinite(a.start_frame)) meta.fail("start frame must be finite");

  ByteReader coor(find(kCoor), name, "section COOR");
  const std::uint32_t system = coor.u32();
  a.hc_resolution = coor.i32();
  const std::uint32_t reference = coor.u32();
  coor.expect_end();
  if (system > 2) coor.fail("unknown coordinate system " + std::to_string(system));
  a.coordinates = system == 0 ? CoordinateSystem::mvc : system == 1 ? CoordinateSystem::green
                                                                     : CoordinateSystem::harmonic;
  if (a.hc_resolution < 1) coor.fail("hc resolution must be >= 1");
  if (a.coordinates == CoordinateSystem::harmonic && (a.hc_resolution < 4 || a.hc_resolution > 4096))
    coor.fail("harmonic coordinates at resolution " + std::to_string(a.hc_resolution) + ", outside [4, 4096]");
  if (reference >= frames) coor.fail("reference frame " + std::to_string(reference) + " outside [0, " +
                                     std::to_string(frames) + ")");
  a.reference_frame = reference;

  // The faces first: the decimal point codec predicts from mesh neighbours.
  const std::string_view pnts = find(kPoints);
  ByteReader pnts_head(pnts, name, "section PNTS");
  const std::uint32_t point_count = pnts_head.u32();
  a.reference_faces = decode_faces(find(kFaces), point_count, name, "section FACE", budget);
  DecodedPoints points = decode_points(pnts, name, "section PNTS", budget, &a.reference_faces);
  const std::uint8_t points_codec = points.codec;
  if (points.V.rows() == 0) throw FormatError(name, "section PNTS: no points");
  a.reference_points = std::move(points.V);

  info.point_codec = points_codec == kPointsDecimal ? "decimal ranks" : "meshopt";
  info.face_codec = find(kFaces)[4] == static_cast<char>(kFacesMeshopt) ? "meshopt" : "corner deltas";

  ByteReader cage(find(kCage), name, "section CAGE");
  DecodedPoints cage_points = decode_points(cage.block(), name, "section CAGE (vertices)", budget);
  a.cage_vertices = std::move(cage_points.V);
  a.cage_faces = decode_faces(cage.rest(), a.cage_vertices.rows(), name, "section CAGE (faces)", budget);
  if (a.cage_vertices.rows() < 4 || a.cage_faces.rows() < 4)
    cage.fail("a cage needs at least 4 vertices and 4 faces");

  const Index nv = a.cage_vertices.rows();
  if (a.coordinates == CoordinateSystem::harmonic) {
    // The grid the decoder will solve, from the cage's box: bounded before
    // anything is computed on it.
    const Eigen::MatrixXd& C = a.cage_vertices;
    if (!((C.colwise().maxCoeff() - C.colwise().minCoeff()).maxCoeff() > 0)) cage.fail("the cage has no extent");
    const Eigen::Vector3i grid = harmonic_grid_size(C, a.hc_resolution);
    const std::uint64_t nodes = std::uint64_t(grid(0)) * std::uint64_t(grid(1)) * std::uint64_t(grid(2));
    if (nodes > options.max_hc_grid_nodes)
      coor.fail("harmonic coordinates at resolution " + std::to_string(a.hc_resolution) + " need a grid of " +
                std::to_string(grid(0)) + " x " + std::to_string(grid(1)) + " x " + std::to_string(grid(2)) +
                " = " + std::to_string(nodes) + " nodes for this cage, more than the decoder allows (" +
                std::to_string(options.max_hc_grid_nodes) + ")");
  }
  const Index max_rows = a.coordinates == CoordinateSystem::green ? nv + a.cage_faces.rows() : nv;
  // What a player allocates to decode the frames, bounded before the frames
  // are: the points of every frame (#P by 3T doubles) and the coordinates
  // (#P by m, float32 and float64).
  const std::string_view fram = find(kFrames);
  const std::uint64_t fram_rows = std::min<std::uint64_t>(ByteReader(fram, name, "section FRAM").u32(),
                                                     static_cast<std::uint64_t>(max_rows));
  const std::uint64_t n = a.reference_points.rows();
  budget.take({n, 3, frames}, sizeof(double), "decoding the frames (points x 3 x frames)");
  budget.take({n, fram_rows}, sizeof(double) + sizeof(float), "decoding the frames (points x unknowns)");
  DecodedFrames decoded = decode_frames(fram, nv, max_rows, frames, a.cage_faces, name, budget);
  a.cages = std::move(decoded.cages);

  info.points = a.reference_points.rows();
  info.faces = a.reference_faces.rows();
  info.cage_vertices = nv;
  info.cage_faces = a.cage_faces.rows();
  info.unknowns = a.cages.rows();
  info.frames = frames;
  info.coordinates = a.coordinates;
  info.hc_resolution = a.hc_resolution;
  info.reference_frame = a.reference_frame;
  info.fps = a.fps;
  info.start_frame = a.start_frame;
  info.point_precision_bytes = points.precision;
  info.point_decimal_digits = points.digits;
  info.bits = decoded.bits;
  info.vertex_step = decoded.blocks[0].step;
  info.face_vector_step = a.cages.rows() > nv ? decoded.blocks[1].step : 0.0;
  info.predictor = predictor_name(decoded.predictor);
  info.raw_frame_bytes = static_cast<std::uint64_t>(info.points) * frames * 12;
  return p;
}

}  // namespace

std::string pack_cager(const CagerArchive& a, const PackOptions& options) {
  check_archive(a, options);
  const int level = options.zstd_level;

  ByteWriter meta;
  meta.u32(static_cast<std::uint32_t>(a.cages.cols() / 3));
  meta.u32(0);
  meta.f64(a.fps);
  meta.f64(a.start_frame);

  ByteWriter coor;
  coor.u32(system_code(a.coordinates));
  coor.i32(a.hc_resolution);
  coor.u32(static_cast<std::uint32_t>(a.reference_frame));

  ByteWriter cage;
  cage.block(encode_points(a.cage_vertices, level));
  cage.bytes(encode_faces(a.cage_faces, level, a.cage_vertices.rows()));

  const std::vector<std::pair<Tag, std::string>> sections = {
      {kMeta, std::move(meta.str())},
      {kCoor, std::move(coor.str())},
      {kPoints, encode_points(a.reference_points, level, &a.reference_faces)},
      {kFaces, encode_faces(a.reference_faces, level, a.reference_points.rows())},
      {kCage, std::move(cage.str())},
      {kFrames, encode_frames(a, options)},
  };

  ByteWriter table;
  std::uint64_t offset = kHeaderSize + sections.size() * kTableEntrySize;
  for (const auto& [tag, payload] : sections) {
    table.bytes(std::string_view(tag.data(), tag.size()));
    table.u32(crc32(payload));
    table.u64(offset);
    table.u64(payload.size());
    offset += payload.size();
  }
  ByteWriter file;
  file.bytes(std::string_view(kMagic.data(), kMagic.size()));
  file.u16(kVersionMajor);
  file.u16(kVersionMinor);
  file.u32(static_cast<std::uint32_t>(sections.size()));
  file.u64(offset);
  file.u32(0);
  file.u32(crc32_update(crc32(file.str()), table.str()));
  file.bytes(table.str());
  for (const auto& section : sections) file.bytes(section.second);
  return std::move(file.str());
}

CagerArchive unpack_cager(std::string_view bytes, const std::string& name, const UnpackOptions& options) {
  return parse(bytes, name, options).archive;
}

void write_cager_file(const std::string& path, const CagerArchive& archive, const PackOptions& options) {
  internal::write_file_atomic(path, pack_cager(archive, options));
}

CagerArchive read_cager_file(const std::string& path, const UnpackOptions& options) {
  return unpack_cager(internal::read_file(path), path, options);
}

CagerInfo describe_cager(std::string_view bytes, const std::string& name, const UnpackOptions& options) {
  return parse(bytes, name, options).info;
}

Eigen::MatrixXd quantised_cages(MatrixCRef cages, Index cage_vertex_count, int bits, std::int64_t levels) {
  PackOptions options;
  options.bits = bits;
  options.levels = levels;
  return quantised_cages(cages, cage_vertex_count, options);
}

Eigen::MatrixXd quantised_cages(MatrixCRef cages, Index cage_vertex_count, const PackOptions& options) {
  const int bits = options.bits;
  if (bits < 2 || bits > 24) throw InvalidInputError("bits must be in [2, 24]");
  if (options.levels < 0 || options.levels > max_level(bits))
    throw InvalidInputError("levels must be in [1, 2^bits - 1], or 0 for 2^bits - 1");
  if (options.influence.size() != 0 && options.influence.size() != cages.rows())
    throw InvalidInputError("influence: one value per row of the cages expected");
  if (cages.cols() % 3 != 0) throw InvalidInputError("cages must be m by 3T");
  if (!cages.allFinite()) throw InvalidInputError("cages: non-finite value");
  const Eigen::MatrixXd C = cages;
  const std::vector<QuantBlock> blocks = make_blocks(C, cage_vertex_count, bits, options.levels);
  const std::vector<int> shifts = row_shifts(options.influence, cage_vertex_count);
  return dequantise(quantise(C, blocks, bits, shifts), C.rows(), C.cols() / 3, blocks, shifts);
}

}  // namespace cager
