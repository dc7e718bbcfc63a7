// NumPy .npy arrays. The header is a Python dict literal; rather than accept
// anything that looks roughly right, this reads exactly the grammar NumPy
// writes (three keys, string/bool/tuple values, optional trailing comma,
// space and newline padding) and rejects everything else with a FormatError,
// because a header that is misread silently gives a wrongly shaped matrix.

#include <cager/errors.hpp>
#include <cager/io/npy.hpp>

#include "internal/atomic_file.hpp"
#include "io/file_util.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <memory>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace cager {
namespace {

constexpr char kMagic[6] = {'\x93', 'N', 'U', 'M', 'P', 'Y'};

struct NpyHeader {
  char kind = 'f';        ///< 'f' float, 'i' signed, 'u' unsigned, 'b' bool
  int item_size = 8;      ///< bytes per element
  bool big = false;       ///< big-endian elements
  bool fortran = false;   ///< column-major
  Index rows = 0;
  Index cols = 0;         ///< 1 for a 1-D array (read as a column)
  std::size_t data_offset = 0;
};

/// Recursive-descent reader of the header dict.
class DictParser {
 public:
  DictParser(const std::string& path, std::string_view text) : path_(path), text_(text) {}

  NpyHeader parse() {
    std::optional<std::string> descr;
    std::optional<bool> fortran;
    std::optional<std::vector<std::int64_t>> shape;
    skip_space();
    expect('{');
    skip_space();
    while (!at('}')) {
      const std::string key = parse_string();
      skip_space();
      expect(':');
      skip_space();
      if (key == "descr") {
        if (descr) fail("duplicate key 'descr'");
        descr = parse_string();
      } else if (key == "fortran_order") {
        if (fortran) fail("duplicate key 'fortran_order'");
        fortran = parse_bool();
      } else if (key == "shape") {
        if (shape) fail("duplicate key 'shape'");
        shape = parse_shape();
      } else {
        fail("unexpected key '" + key + "'");
      }
      skip_space();
      if (at('}')) break;
      expect(',');
      skip_space();
    }
    expect('}');
    // NumPy pads the header with spaces and ends it with a newline.
    for (; pos_ < text_.size(); ++pos_)
      if (text_[pos_] != ' ' && text_[pos_] != '\n' && text_[pos_] != '\t' && text_[pos_] != '\r')
        fail("unexpected text after the header dict");
    if (!descr || !fortran || !shape) fail("header lacks one of 'descr', 'fortran_order', 'shape'");

    NpyHeader h;
    parse_descr(*descr, h);
    h.fortran = *fortran;
    if (shape->size() == 1) {
      h.rows = (*shape)[0];
      h.cols = 1;
    } else if (shape->size() == 2) {
      h.rows = (*shape)[0];
      h.cols = (*shape)[1];
    } else {
      fail("only 1-D and 2-D arrays are supported, the shape has " +
           std::to_string(shape->size()) + " dimensions");
    }
    return h;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw FormatError(path_, "bad NPY header: " + what);
  }
  bool at(char c) const { return pos_ < text_.size() && text_[pos_] == c; }
  void expect(char c) {
    if (!at(c)) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  void skip_space() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
  }

  std::string parse_string() {
    if (!at('\'') && !at('"')) fail("expected a quoted string");
    const char quote = text_[pos_++];
    const std::size_t end = text_.find(quote, pos_);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string s(text_.substr(pos_, end - pos_));
    if (s.find('\\') != std::string::npos) fail("escapes in strings are not supported");
    pos_ = end + 1;
    return s;
  }

  bool parse_bool() {
    if (text_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (text_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    fail("'fortran_order' must be True or False");
  }

  std::vector<std::int64_t> parse_shape() {
    std::vector<std::int64_t> dims;
    expect('(');
    skip_space();
    bool trailing_comma = false;
    while (!at(')')) {
      std::int64_t d = 0;
      const char* begin = text_.data() + pos_;
      const auto [ptr, ec] = std::from_chars(begin, text_.data() + text_.size(), d);
      if (ec != std::errc() || ptr == begin || d < 0) fail("bad dimension in 'shape'");
      pos_ += static_cast<std::size_t>(ptr - begin);
      if (at('L')) ++pos_;  // Python 2 long literals, as old NumPy wrote them
      dims.push_back(d);
      skip_space();
      trailing_comma = false;
      if (at(')')) break;
      expect(',');
      trailing_comma = true;
      skip_space();
    }
    expect(')');
    // Python needs the comma in a 1-tuple: "(3)" is an int, not a shape.
    if (dims.size() == 1 && !trailing_comma) fail("a 1-D 'shape' must be written (n,)");
    return dims;
  }

  void parse_descr(const std::string& d, NpyHeader& h) const {
    // byte order, kind, size: "<f8", ">i4", "|u1", "=f4"; '=' is native, '|' is "not applicable".
    if (d.size() < 3 || std::string_view("<>|=").find(d[0]) == std::string_view::npos)
      fail("unsupported dtype '" + d + "'");
    h.big = d[0] == '>' || (d[0] == '=' && std::endian::native == std::endian::big);
    h.kind = d[1];
    int size = 0;
    const auto [ptr, ec] = std::from_chars(d.data() + 2, d.data() + d.size(), size);
    if (ec != std::errc() || ptr != d.data() + d.size()) fail("unsupported dtype '" + d + "'");
    h.item_size = size;
    const bool ok = (h.kind == 'f' && (size == 4 || size == 8)) ||
                    ((h.kind == 'i' || h.kind == 'u') &&
                     (size == 1 || size == 2 || size == 4 || size == 8)) ||
                    (h.kind == 'b' && size == 1);
    if (!ok) fail("unsupported dtype '" + d + "' (float32/64, (u)int8..64 and bool are read)");
    if (d[0] == '|' && size != 1) fail("byte order '|' on a multi-byte dtype '" + d + "'");
  }

  const std::string& path_;
  std::string_view text_;
  std::size_t pos_ = 0;
};

NpyHeader read_header(const internal::InputFile& file) {
  const std::string& path = file.path();
  unsigned char pre[12] = {};
  if (file.size() < 10)
    throw FormatError(path, "truncated NPY file: " + std::to_string(file.size()) + " bytes");
  file.read_at(0, pre, file.size() < 12 ? 10 : 12);
  if (std::memcmp(pre, kMagic, sizeof kMagic) != 0)
    throw FormatError(path, "not an NPY file (bad magic)");
  const int major = pre[6];
  const int minor = pre[7];
  if (major < 1 || major > 3 || minor != 0)
    throw FormatError(path, "unsupported NPY format version " + std::to_string(major) + "." +
                                std::to_string(minor));
  std::size_t prefix = 10;
  std::uint64_t header_len = internal::load<std::uint16_t>(pre + 8, false);
  if (major >= 2) {
    if (file.size() < 12) throw FormatError(path, "truncated NPY header");
    prefix = 12;
    header_len = internal::load<std::uint32_t>(pre + 8, false);
  }
  if (header_len > file.size() - prefix)
    throw FormatError(path, "truncated NPY header: " + std::to_string(header_len) +
                                " header bytes announced, " + std::to_string(file.size() - prefix) +
                                " present");
  std::string text(static_cast<std::size_t>(header_len), '\0');
  file.read_at(prefix, text.data(), text.size());
  // Versions 1 and 2 are latin-1 (in practice ASCII), version 3 UTF-8; the
  // grammar only ever needs ASCII.
  NpyHeader h = DictParser(path, text).parse();
  h.data_offset = prefix + static_cast<std::size_t>(header_len);

  std::uint64_t expected = 0;
  const bool overflow =
      __builtin_mul_overflow(static_cast<std::uint64_t>(h.rows), static_cast<std::uint64_t>(h.cols),
                             &expected) ||
      __builtin_mul_overflow(expected, static_cast<std::uint64_t>(h.item_size), &expected);
  const std::uint64_t actual = file.size() - h.data_offset;
  if (overflow || expected != actual) {
    const std::string want = overflow ? std::string("more than 2^64") : std::to_string(expected);
    throw FormatError(path, std::string(overflow || expected > actual ? "truncated" : "oversized") +
                                " NPY data: shape (" + std::to_string(h.rows) + ", " +
                                std::to_string(h.cols) + ") needs " + want + " bytes, the file has " +
                                std::to_string(actual));
  }
  return h;
}

/// Reads the data of a validated file into an Eigen matrix, converting each
/// element with `convert(value, row, col)`.
template <typename Out, typename Convert>
Eigen::Matrix<Out, Eigen::Dynamic, Eigen::Dynamic> read_data(const internal::InputFile& file,
                                                            const NpyHeader& h,
                                                            Convert&& convert) {
  std::vector<unsigned char> bytes(static_cast<std::size_t>(file.size() - h.data_offset));
  if (!bytes.empty()) file.read_at(h.data_offset, bytes.data(), bytes.size());
  Eigen::Matrix<Out, Eigen::Dynamic, Eigen::Dynamic> A(h.rows, h.cols);
  // A zero extent may come with a huge other one: do not loop over it.
  if (A.size() == 0) return A;
  auto element = [&](auto tag, const unsigned char* p) {
    using T = decltype(tag);
    return internal::load<T>(p, h.big);
  };
  auto fill = [&](auto tag) {
    const std::size_t size = sizeof(decltype(tag));
    for (Index i = 0; i < h.rows; ++i)
      for (Index j = 0; j < h.cols; ++j) {
        const std::size_t k = h.fortran ? static_cast<std::size_t>(j * h.rows + i)
                                        : static_cast<std::size_t>(i * h.cols + j);
        A(i, j) = convert(element(tag, bytes.data() + k * size), i, j);
      }
  };
  // The integer type of the item size, signed or not as the tags given.
  auto fill_integer = [&](auto i8, auto i16, auto i32, auto i64) {
    switch (h.item_size) {
      case 1: fill(i8); break;
      case 2: fill(i16); break;
      case 4: fill(i32); break;
      default: fill(i64); break;
    }
  };
  switch (h.kind) {
    case 'f': h.item_size == 4 ? fill(float{}) : fill(double{}); break;
    case 'i': fill_integer(std::int8_t{}, std::int16_t{}, std::int32_t{}, std::int64_t{}); break;
    case 'u': fill_integer(std::uint8_t{}, std::uint16_t{}, std::uint32_t{}, std::uint64_t{}); break;
    default: fill(std::uint8_t{}); break;  // bool: one byte, 0 or 1
  }
  return A;
}

std::string where(Index i, Index j) {
  return "element (" + std::to_string(i) + ", " + std::to_string(j) + ")";
}

std::string header_text(const char* descr, Index rows, Index cols) {
  std::string dict = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (" +
                     std::to_string(rows) + ", " + std::to_string(cols) + "), }";
  // NumPy aligns the data on 64 bytes: pad with spaces, end with a newline.
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  if (dict.size() > 65535) throw InvalidInputError("NPY header too long");
  std::string out(kMagic, sizeof kMagic);
  out += '\x01';
  out += '\x00';
  internal::append<std::uint16_t>(out, static_cast<std::uint16_t>(dict.size()), false);
  return out + dict;
}

template <typename T, typename Matrix>
void write_c_order(const std::string& path, const char* descr, const Matrix& A) {
  std::string out = header_text(descr, A.rows(), A.cols());
  const std::size_t start = out.size();
  out.resize(start + static_cast<std::size_t>(A.size()) * sizeof(T));
  char* dst = out.data() + start;
  for (Index i = 0; i < A.rows(); ++i)
    for (Index j = 0; j < A.cols(); ++j, dst += sizeof(T))
      internal::store<T>(dst, static_cast<T>(A(i, j)), false);
  internal::write_file_atomic(path, out);
}

}  // namespace

Eigen::MatrixXd read_npy(const std::string& path) {
  const internal::InputFile file(path);
  const NpyHeader h = read_header(file);
  if (h.kind == 'b')
    return read_data<double>(file, h, [&](auto v, Index i, Index j) {
      if (v > 1) throw FormatError(path, "bool " + where(i, j) + " is neither 0 nor 1");
      return static_cast<double>(v);
    });
  // NaN and infinities are legitimate array values: kept as stored (callers
  // that need finite data check with require_finite).
  return read_data<double>(file, h, [](auto v, Index, Index) { return static_cast<double>(v); });
}

Eigen::MatrixXi read_npy_int(const std::string& path) {
  const internal::InputFile file(path);
  const NpyHeader h = read_header(file);
  constexpr auto kMin = static_cast<double>(std::numeric_limits<int>::min());
  constexpr auto kMax = static_cast<double>(std::numeric_limits<int>::max());
  return read_data<int>(file, h, [&](auto v, Index i, Index j) -> int {
    using T = decltype(v);
    if constexpr (std::is_floating_point_v<T>) {
      if (!(v >= kMin && v <= kMax && std::floor(v) == v))
        throw FormatError(path, where(i, j) + " is not an int32 value");
      return static_cast<int>(v);
    } else {
      if (h.kind == 'b' && v > 1) throw FormatError(path, "bool " + where(i, j) + " is neither 0 nor 1");
      if (!std::in_range<int>(v)) throw FormatError(path, where(i, j) + " does not fit int32");
      return static_cast<int>(v);
    }
  });
}

void write_npy(const std::string& path, MatrixCRef A) {
  write_c_order<double>(path, "<f8", A);
}

void write_npy(const std::string& path, IndexMatrixCRef A) {
  write_c_order<std::int32_t>(path, "<i4", A);
}

struct NpyColumnWriter::State {
  internal::AtomicOutputFile file;
  Index rows, cols, written = 0;
  std::streamoff data = 0;
  State(const std::string& path, Index r, Index c) : file(path), rows(r), cols(c) {}
};

NpyColumnWriter::NpyColumnWriter(const std::string& path, Index rows, Index cols)
    : state_(std::make_unique<State>(path, rows, cols)) {
  if (rows < 0 || cols < 0) throw InvalidInputError(path + ": a negative NPY shape");
  const std::string header = header_text("<f8", rows, cols);
  std::ofstream& out = state_->file.stream();
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  state_->data = static_cast<std::streamoff>(header.size());
}

NpyColumnWriter::~NpyColumnWriter() = default;

void NpyColumnWriter::write(MatrixCRef columns) {
  State& s = *state_;
  if (columns.rows() != s.rows || s.written + columns.cols() > s.cols)
    throw InvalidInputError("NPY columns: " + std::to_string(columns.rows()) + " by " +
                            std::to_string(columns.cols()) + " after " + std::to_string(s.written) +
                            " of the " + std::to_string(s.rows) + " by " + std::to_string(s.cols) + " announced");
  std::string bytes(static_cast<std::size_t>(columns.cols()) * sizeof(double), '\0');
  std::ofstream& out = s.file.stream();
  for (Index i = 0; i < s.rows; ++i) {
    char* dst = bytes.data();
    for (Index j = 0; j < columns.cols(); ++j, dst += sizeof(double))
      internal::store<double>(dst, columns(i, j), false);
    out.seekp(s.data + static_cast<std::streamoff>((i * s.cols + s.written) * 8));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  s.written += columns.cols();
}

void NpyColumnWriter::commit() {
  State& s = *state_;
  if (s.written != s.cols)
    throw InvalidInputError("NPY columns: " + std::to_string(s.written) + " of the " + std::to_string(s.cols) +
                            " announced were written");
  s.file.commit();
}

}  // namespace cager
