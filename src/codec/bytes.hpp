#pragma once
// Byte-level pieces shared by the codecs of the `.cager` container and the
// binary readers of src/io (never installed): fixed-endian loads and stores,
// a little-endian writer and a bounds-checked reader, CRC-32, zstd frames
// checked before they are inflated, the decode budget, zigzag codes and byte
// planes. Everything the file format defines byte by byte is assembled here
// explicitly rather than read through a host-order struct.
//
// May include: the standard library and cager/errors.hpp; zstd stays in the .cpp.

#include <cager/errors.hpp>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace cager::internal {

// ---------------------------------------------------------------------------
// Fixed-endian loads and stores (PC2 and NPY are little-endian, MDD big-endian).

// std::byteswap is C++23; these cover the widths the formats use.
inline std::uint8_t byteswap(std::uint8_t v) { return v; }
inline std::uint16_t byteswap(std::uint16_t v) { return __builtin_bswap16(v); }
inline std::uint32_t byteswap(std::uint32_t v) { return __builtin_bswap32(v); }
inline std::uint64_t byteswap(std::uint64_t v) { return __builtin_bswap64(v); }

/// a * b + c in 64 bits; false on overflow. Sizes announced by a header are
/// computed with it, so that a corrupted count cannot wrap to a small size.
inline bool checked_size(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out) && !__builtin_add_overflow(out, c, &out);
}

/// Unsigned integer of `sizeof(T)` bytes, for byte-level reinterpretation.
template <typename T>
using UintOf = std::conditional_t<
    sizeof(T) == 1, std::uint8_t,
    std::conditional_t<sizeof(T) == 2, std::uint16_t,
                       std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;

/// Loads a T stored in little-endian (`big == false`) or big-endian order.
template <typename T>
T load(const void* src, bool big) {
  static_assert(std::is_trivially_copyable_v<T>);
  UintOf<T> u;
  std::memcpy(&u, src, sizeof(T));
  if constexpr (sizeof(T) > 1) {
    if (big != (std::endian::native == std::endian::big)) u = byteswap(u);
  }
  return std::bit_cast<T>(u);
}

/// Stores `value` in little-endian (`big == false`) or big-endian order.
template <typename T>
void store(void* dst, T value, bool big) {
  static_assert(std::is_trivially_copyable_v<T>);
  auto u = std::bit_cast<UintOf<T>>(value);
  if constexpr (sizeof(T) > 1) {
    if (big != (std::endian::native == std::endian::big)) u = byteswap(u);
  }
  std::memcpy(dst, &u, sizeof(T));
}

/// Appends `value` to `out` in the given byte order.
template <typename T>
void append(std::string& out, T value, bool big) {
  char bytes[sizeof(T)];
  store(bytes, value, big);
  out.append(bytes, sizeof(T));
}

// ---------------------------------------------------------------------------
// Little-endian serialisation of the container, independent of the host.

class ByteWriter {
 public:
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { append(out_, v, false); }
  void u32(std::uint32_t v) { append(out_, v, false); }
  void i32(std::int32_t v) { append(out_, v, false); }
  void u64(std::uint64_t v) { append(out_, v, false); }
  void f32(float v) { append(out_, v, false); }
  void f64(double v) { append(out_, v, false); }
  void bytes(std::string_view b) { out_.append(b); }
  /// A u32 length followed by the bytes.
  void block(std::string_view b) {
    u32(static_cast<std::uint32_t>(b.size()));
    bytes(b);
  }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

/// Reads what ByteWriter writes; every read past the end, and every failure a
/// caller reports through fail(), is a FormatError "<name>: <what>: <why>".
class ByteReader {
 public:
  ByteReader(std::string_view data, const std::string& name, std::string what)
      : data_(data), name_(name), what_(std::move(what)) {}

  std::uint8_t u8() { return get<std::uint8_t>(); }
  std::uint16_t u16() { return get<std::uint16_t>(); }
  std::uint32_t u32() { return get<std::uint32_t>(); }
  std::int32_t i32() { return get<std::int32_t>(); }
  std::uint64_t u64() { return get<std::uint64_t>(); }
  float f32() { return get<float>(); }
  double f64() { return get<double>(); }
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
  const std::string& name() const { return name_; }

 private:
  void need(std::size_t n) const {
    if (n > data_.size() - pos_) fail("truncated (needs " + std::to_string(n) + " more bytes, has " +
                                      std::to_string(data_.size() - pos_) + ")");
  }
  template <typename T>
  T get() {
    need(sizeof(T));
    const T v = load<T>(data_.data() + pos_, false);
    pos_ += sizeof(T);
    return v;
  }
  std::string_view data_;
  std::size_t pos_ = 0;
  const std::string& name_;
  std::string what_;
};

// ---------------------------------------------------------------------------
// Checksums and entropy coding.

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as zlib and PNG use,
/// continued from `crc` (0 to start).
std::uint32_t crc32_update(std::uint32_t crc, std::string_view bytes);
inline std::uint32_t crc32(std::string_view bytes) { return crc32_update(0, bytes); }

/// One zstd frame of `src` at `level` (Error if zstd fails).
std::string zstd_compress(std::string_view src, int level);

/// Decompresses one zstd frame whose declared content size must be `expected`
/// (or at most `expected` when `exact` is false), checked before allocating;
/// failures are reported through `where`.
std::string zstd_decompress(std::string_view src, std::size_t expected, bool exact, const ByteReader& where);

/// What the decoder may still allocate; every allocation sized by the file
/// goes through take() first, so a lying count fails instead of allocating.
class DecodeBudget {
 public:
  DecodeBudget(std::size_t bytes, const std::string& name) : left_(bytes), name_(name) {}
  /// count * unit bytes, checked for overflow and against the budget.
  std::size_t take(std::uint64_t count, std::uint64_t unit, const std::string& what);
  /// The product of `counts` times unit bytes, each partial product checked
  /// against the budget (so the product never overflows).
  std::size_t take(std::initializer_list<std::uint64_t> counts, std::uint64_t unit, const std::string& what);

 private:
  std::size_t left_;
  const std::string& name_;
};

// ---------------------------------------------------------------------------
// Residual coding shared by the point, face and frame codecs.

/// Zigzag code of a signed residual (0, -1, 1, -2, ... to 0, 1, 2, 3, ...).
inline std::uint64_t zigzag(std::int64_t r) {
  return (static_cast<std::uint64_t>(r) << 1) ^ static_cast<std::uint64_t>(r >> 63);
}
inline std::int64_t unzigzag(std::uint64_t z) {
  return static_cast<std::int64_t>(z >> 1) ^ -static_cast<std::int64_t>(z & 1u);
}

/// Values stored least significant byte first, plane by plane (byte b of
/// value i at b * z.size() + i), so zstd sees the mostly-zero high bytes as
/// long runs: the low `planes` bytes of each value. to_planes below picks
/// the fewest planes that hold every value (`planes` receives it, at least
/// 1, at most sizeof(U)).
template <typename U>
std::string planes_of(const std::vector<U>& z, int planes) {
  std::string out(z.size() * static_cast<std::size_t>(planes), '\0');
  for (int b = 0; b < planes; ++b)
    for (std::size_t i = 0; i < z.size(); ++i)
      out[b * z.size() + i] = static_cast<char>((z[i] >> (8 * b)) & 0xFFu);
  return out;
}

/// The same in the fewest planes that hold every value.
template <typename U>
std::string to_planes(const std::vector<U>& z, int& planes) {
  U largest = 0;
  for (U v : z) largest = v > largest ? v : largest;
  planes = 1;
  while (planes < static_cast<int>(sizeof(U)) && (largest >> (8 * planes)) != 0) ++planes;
  return planes_of(z, planes);
}

/// Value i of `count` values stored by to_planes in `planes` planes.
inline std::uint64_t from_planes(std::string_view bytes, std::size_t count, int planes, std::size_t i) {
  std::uint64_t v = 0;
  for (int b = 0; b < planes; ++b)
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[b * count + i])) << (8 * b);
  return v;
}

}  // namespace cager::internal
