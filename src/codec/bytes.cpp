#include "codec/bytes.hpp"

#include <zstd.h>

#include <array>

namespace cager::internal {
namespace {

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

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, std::string_view bytes) {
  crc = ~crc;
  for (unsigned char b : bytes) crc = kCrcTable[(crc ^ b) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

std::string zstd_compress(std::string_view src, int level) {
  std::string out(ZSTD_compressBound(src.size()), '\0');
  const std::size_t n = ZSTD_compress(out.data(), out.size(), src.data(), src.size(), level);
  if (ZSTD_isError(n)) throw Error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

std::string zstd_decompress(std::string_view src, std::size_t expected, bool exact, const ByteReader& where) {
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

std::size_t DecodeBudget::take(std::uint64_t count, std::uint64_t unit, const std::string& what) {
  if (unit != 0 && count > left_ / unit)
    throw FormatError(name_, what + ": claims " + std::to_string(count) + " elements of " +
                                 std::to_string(unit) + " bytes, more than the decoder allows");
  left_ -= static_cast<std::size_t>(count * unit);
  return static_cast<std::size_t>(count * unit);
}

std::size_t DecodeBudget::take(std::initializer_list<std::uint64_t> counts, std::uint64_t unit,
                               const std::string& what) {
  std::string claim;
  for (std::uint64_t c : counts) claim += (claim.empty() ? "" : " x ") + std::to_string(c);
  const std::string refusal =
      what + ": claims " + claim + " elements of " + std::to_string(unit) + " bytes, more than the decoder allows";
  std::uint64_t total = unit;
  for (std::uint64_t c : counts) {
    if (c != 0 && total > left_ / c) throw FormatError(name_, refusal);
    total *= c;
  }
  if (total > left_) throw FormatError(name_, refusal);
  left_ -= static_cast<std::size_t>(total);
  return static_cast<std::size_t>(total);
}

}  // namespace cager::internal
