// Wavefront OBJ, `v` and `f` records only.
//
// Why a parser of our own rather than tinyobjloader: tinyobjloader reports no
// line numbers, silently turns a malformed number into 0 and re-indexes
// vertices per face corner. cager needs the opposite on all three counts: a
// FormatError with file and line for every malformed record, and vertex
// order kept exactly (row i of V is the i-th `v` line, since the same row is
// point i of every frame of a sequence). The grammar needed is small, so the
// file is read in one call and parsed in place with std::from_chars, which is
// exact (correctly rounded) and locale-independent.

#include <cager/errors.hpp>
#include <cager/io/obj.hpp>

#include "internal/atomic_file.hpp"
#include "io/file_util.hpp"

#include <algorithm>
#include <iterator>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace cager {
namespace {

/// Blanks inside a record ('\r' included, so CRLF files read the same).
bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/// A character that ends a token: a blank, the end of the line, a comment.
bool ends_token(const char* p, const char* end) {
  return p == end || is_blank(*p) || *p == '\n' || *p == '#';
}

/// A token for an error message: at most 32 characters, non-printable bytes as '?'.
std::string quoted(std::string_view token) {
  std::string out = "'";
  for (char c : token.substr(0, 32)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (token.size() > 32) out += "...";
  return out + "'";
}

/// Records that are legal OBJ but carry nothing cager uses (texture and normal
/// data, grouping, materials, free-form geometry, rendering attributes).
bool is_ignored_keyword(std::string_view k) {
  static constexpr std::string_view kIgnored[] = {
      "vt",   "vn",     "vp",    "o",       "g",        "s",         "usemtl",
      "mtllib", "l",    "p",     "mg",      "cstype",   "deg",       "bmat",
      "step", "curv",   "curv2", "surf",    "parm",     "trim",      "hole",
      "scrv", "sp",     "end",   "con",     "bevel",    "c_interp",  "d_interp",
      "lod",  "usemap", "maplib", "shadow_obj", "trace_obj", "ctech", "stech"};
  return std::find(std::begin(kIgnored), std::end(kIgnored), k) != std::end(kIgnored);
}

/// Parses the text in place, one pass, with a cursor `p_`: every token is
/// parsed where it lies (std::from_chars stops at the first character that is
/// not part of a number, which is then checked to be a delimiter), so no line
/// or token is copied or scanned twice.
class ObjParser {
 public:
  ObjParser(const std::string& path, std::string_view text)
      : path_(path), p_(text.data()), end_(text.data() + text.size()) {
    // About 30 bytes per vertex line is typical; the guess only saves reallocations.
    coords_.reserve(text.size() / 30 * 3);
  }

  Mesh parse() {
    while (p_ < end_) {
      ++line_;
      skip_blanks();
      if (p_ == end_) break;
      const char* k = p_;
      while (!ends_token(p_, end_)) ++p_;
      const std::string_view keyword(k, static_cast<std::size_t>(p_ - k));
      if (keyword == "v") {
        parse_vertex();
      } else if (keyword == "f") {
        parse_face();
      } else if (keyword.empty() || is_ignored_keyword(keyword)) {
        // A blank line, a comment or an ignored record.
      } else {
        fail("unknown record " + quoted(keyword));
      }
      skip_line();
    }
    return finish();
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw FormatError(path_, line_, what); }

  void skip_blanks() {
    while (p_ < end_ && is_blank(*p_)) ++p_;
  }
  /// Moves past the end of the current line (after a comment, if any).
  void skip_line() {
    const void* nl = std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
    p_ = nl ? static_cast<const char*>(nl) + 1 : end_;
  }
  /// Skips blanks; true if another token follows on this line.
  bool next_token() {
    skip_blanks();
    return p_ < end_ && *p_ != '\n' && *p_ != '#';
  }
  /// The token at `from`, for an error message.
  std::string token_at(const char* from) const {
    const char* e = from;
    while (!ends_token(e, end_)) ++e;
    return quoted(std::string_view(from, static_cast<std::size_t>(e - from)));
  }

  void parse_vertex() {
    // x y z, then an optional w and/or an r g b colour: 3 to 7 numbers, the
    // extra ones checked as numbers and ignored.
    int count = 0;
    for (; next_token(); ++count) {
      const char* token = p_;
      // from_chars rejects a leading '+', which some exporters write.
      if (*p_ == '+' && p_ + 1 < end_ && p_[1] != '-') ++p_;
      double value = 0.0;
      const auto [ptr, ec] = std::from_chars(p_, end_, value);
      if (ec != std::errc() || !ends_token(ptr, end_))
        fail("bad number " + token_at(token) + " in vertex");
      p_ = ptr;
      if (!std::isfinite(value)) fail("non-finite coordinate " + token_at(token) + " in vertex");
      if (count < 3) coords_.push_back(value);
      if (count == 7) fail("too many values in vertex (at most x y z w r g b)");
    }
    if (count < 3)
      fail("vertex has " + std::to_string(count) + " coordinate" + (count == 1 ? "" : "s") +
           ", expected 3");
  }

  /// An optionally signed decimal integer at p_ (at most 18 digits, so that it
  /// cannot overflow); false if there is none.
  bool parse_int(std::int64_t& value) {
    const char* p = p_;
    const bool negative = p < end_ && *p == '-';
    if (p < end_ && (*p == '-' || *p == '+')) ++p;
    const char* digits = p;
    // At most 18 digits are accumulated (below 10^18 < 2^63); a 19th digit
    // is refused before it is multiplied in.
    std::int64_t v = 0;
    while (p < end_ && *p >= '0' && *p <= '9') {
      if (p - digits == 18) return false;
      v = v * 10 + (*p++ - '0');
    }
    if (p == digits) return false;
    value = negative ? -v : v;
    p_ = p;
    return true;
  }

  /// The 0-based vertex index of one face corner `v`, `v/vt`, `v/vt/vn` or `v//vn`.
  int parse_corner() {
    const char* token = p_;
    std::int64_t index = 0;
    if (!parse_int(index) || !(ends_token(p_, end_) || *p_ == '/'))
      fail("bad vertex index " + token_at(token) + " in face");
    if (*p_ == '/') {
      // The texture and normal references must be integers too (vt may be
      // empty when vn is given); they are checked, then ignored.
      ++p_;
      std::int64_t unused = 0;
      const bool has_vt = parse_int(unused);
      bool ok = ends_token(p_, end_) ? has_vt : *p_ == '/';
      if (ok && !ends_token(p_, end_)) {
        ++p_;
        ok = parse_int(unused) && ends_token(p_, end_);
      }
      if (!ok) fail("bad face corner " + token_at(token));
    }
    const auto defined = static_cast<std::int64_t>(coords_.size() / 3);
    if (index == 0) fail("face index 0 (OBJ indices start at 1)");
    // Negative indices count back from the last vertex defined so far.
    const std::int64_t zero_based = index > 0 ? index - 1 : defined + index;
    if (zero_based < 0)
      fail("face index " + std::to_string(index) + " out of range (" + std::to_string(defined) +
           " vertices defined so far)");
    if (zero_based >= std::numeric_limits<int>::max())
      fail("face index " + token_at(token) + " too large");
    // A positive index may only be checked once every vertex is known.
    if (zero_based >= defined && zero_based > forward_max_) {
      forward_max_ = zero_based;
      forward_line_ = line_;
    }
    return static_cast<int>(zero_based);
  }

  void parse_face() {
    corners_.clear();
    while (next_token()) corners_.push_back(parse_corner());
    if (corners_.size() < 3)
      fail("face has " + std::to_string(corners_.size()) + " corners, expected at least 3");
    // Fan triangulation keeps the polygon's orientation.
    for (std::size_t k = 1; k + 1 < corners_.size(); ++k) {
      faces_.push_back(corners_[0]);
      faces_.push_back(corners_[k]);
      faces_.push_back(corners_[k + 1]);
    }
  }

  Mesh finish() {
    const auto n = static_cast<Index>(coords_.size() / 3);
    if (forward_max_ >= n) {
      line_ = forward_line_;
      fail("face index " + std::to_string(forward_max_ + 1) + " out of range (the file has " +
           std::to_string(n) + " vertices)");
    }
    Mesh mesh;
    mesh.V = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
        coords_.data(), n, 3);
    mesh.F = Eigen::Map<const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>>(
        faces_.data(), static_cast<Index>(faces_.size() / 3), 3);
    return mesh;
  }

  const std::string& path_;
  const char* p_;
  const char* end_;
  std::size_t line_ = 0;
  std::vector<double> coords_;
  std::vector<int> faces_;
  std::vector<int> corners_;
  std::int64_t forward_max_ = -1;
  std::size_t forward_line_ = 0;
};

void append_double(std::string& out, double x) {
  // Same text as printf("%.17g"): 17 significant digits round-trip any double.
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 17);
  out.append(buf, ptr);
}

void append_int(std::string& out, long long i) {
  char buf[24];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, i);
  out.append(buf, ptr);
}

}  // namespace

Mesh read_obj(const std::string& path) {
  const std::string text = internal::read_whole_file(path);
  return ObjParser(path, text).parse();
}

void write_obj(const std::string& path, MatrixCRef V, IndexMatrixCRef F,
               const std::string& comment) {
  if (V.cols() != 3)
    throw InvalidInputError(path + ": V must be #V by 3, got " + std::to_string(V.rows()) +
                            " by " + std::to_string(V.cols()));
  if (F.size() > 0 && F.cols() != 3)
    throw InvalidInputError(path + ": F must be #F by 3, got " + std::to_string(F.rows()) +
                            " by " + std::to_string(F.cols()));
  if (!V.allFinite()) throw InvalidInputError(path + ": V has NaN or infinite entries");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw InvalidInputError(path + ": F has an index outside [0, " + std::to_string(V.rows()) +
                            ")");

  std::string out;
  out.reserve(static_cast<std::size_t>(V.rows()) * 64 + static_cast<std::size_t>(F.rows()) * 24);
  std::string_view rest = comment;
  while (!rest.empty()) {
    const std::size_t nl = rest.find('\n');
    out += "# ";
    out += rest.substr(0, nl);
    out += '\n';
    rest = nl == std::string_view::npos ? std::string_view() : rest.substr(nl + 1);
  }
  for (Index i = 0; i < V.rows(); ++i) {
    out += 'v';
    for (Index c = 0; c < 3; ++c) {
      out += ' ';
      append_double(out, V(i, c));
    }
    out += '\n';
  }
  for (Index f = 0; f < F.rows(); ++f) {
    out += 'f';
    for (Index c = 0; c < 3; ++c) {
      out += ' ';
      append_int(out, static_cast<long long>(F(f, c)) + 1);
    }
    out += '\n';
  }
  internal::write_file_atomic(path, out);
}

}  // namespace cager
