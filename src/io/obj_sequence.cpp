// One OBJ file per frame. The frame order comes from the file names, so they
// are sorted naturally (frame_2 before frame_10, as a person numbers frames,
// whatever the zero padding). Globbing is done here rather than with glob(3)
// so that the matching and the error messages are the same on every platform.

#include <cager/errors.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/obj_sequence.hpp>

#include "internal/parallel.hpp"

#include <algorithm>
#include <cctype>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace cager {
namespace fs = std::filesystem;

bool glob_match(std::string_view pattern, std::string_view name) {
  if (!name.empty() && name[0] == '.' && (pattern.empty() || pattern[0] != '.')) return false;
  std::size_t p = 0, n = 0;
  // Backtracking point of the last '*': where it started in the pattern and
  // how much of the name it has swallowed so far.
  std::size_t star_p = std::string_view::npos, star_n = 0;
  while (n < name.size()) {
    bool matched = false;
    std::size_t next_p = p;
    if (p < pattern.size()) {
      const char c = pattern[p];
      if (c == '*') {
        star_p = p++;
        star_n = n;
        continue;
      }
      if (c == '?') {
        matched = true;
        next_p = p + 1;
      } else if (c == '[') {
        // A set; an unterminated '[' is an ordinary character.
        std::size_t q = p + 1;
        const bool negate = q < pattern.size() && (pattern[q] == '!' || pattern[q] == '^');
        if (negate) ++q;
        const std::size_t first = q;
        bool in_set = false;
        while (q < pattern.size() && (pattern[q] != ']' || q == first)) {
          if (q + 2 < pattern.size() && pattern[q + 1] == '-' && pattern[q + 2] != ']') {
            in_set |= pattern[q] <= name[n] && name[n] <= pattern[q + 2];
            q += 3;
          } else {
            in_set |= pattern[q] == name[n];
            ++q;
          }
        }
        if (q < pattern.size()) {
          matched = in_set != negate;
          next_p = q + 1;
        } else {
          matched = c == name[n];
          next_p = p + 1;
        }
      } else {
        matched = c == name[n];
        next_p = p + 1;
      }
    }
    if (matched) {
      p = next_p;
      ++n;
    } else if (star_p != std::string_view::npos) {
      p = star_p + 1;
      n = ++star_n;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

bool natural_less(std::string_view a, std::string_view b) {
  auto digit = [](char c) { return c >= '0' && c <= '9'; };
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      // Compare the values without converting (runs may exceed 64 bits).
      std::size_t iz = i, jz = j;
      while (iz + 1 < ie && a[iz] == '0') ++iz;
      while (jz + 1 < je && b[jz] == '0') ++jz;
      const std::string_view da = a.substr(iz, ie - iz), db = b.substr(jz, je - jz);
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return a.size() - i < b.size() - j;
  return a < b;
}

namespace {

bool has_wildcard(std::string_view s) { return s.find_first_of("*?[") != std::string_view::npos; }

bool is_obj_name(const std::string& name) {
  if (name.size() < 4) return false;
  std::string ext = name.substr(name.size() - 4);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".obj";
}

/// Regular files of `dir` whose name satisfies `keep`, as `dir / name`
/// (or just `name` when dir is empty), in natural order.
template <typename Keep>
std::vector<std::string> list_files(const fs::path& dir, const std::string& spec, Keep&& keep) {
  std::error_code ec;
  const fs::path where = dir.empty() ? fs::path(".") : dir;
  fs::directory_iterator it(where, ec);
  if (ec) throw IoError(spec + ": cannot list directory " + where.string() + ": " + ec.message());
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : it) {
    std::error_code type_ec;
    if (!entry.is_regular_file(type_ec)) continue;
    std::string name = entry.path().filename().string();
    if (keep(name)) names.push_back(std::move(name));
  }
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    return natural_less(a, b);
  });
  std::vector<std::string> paths;
  paths.reserve(names.size());
  for (const std::string& name : names) paths.push_back(dir.empty() ? name : (dir / name).string());
  return paths;
}

/// Runs body(i) for every i in [0, n) in parallel and rethrows the exception
/// of the smallest i that failed, so that errors do not depend on threads.
template <typename Body>
void for_each_frame(Index n, Body&& body) {
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(n));
  internal::parallel_for_dynamic(n, 1, [&](std::ptrdiff_t i) {
    try {
      body(static_cast<Index>(i));
    } catch (...) {
      errors[static_cast<std::size_t>(i)] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace

std::vector<std::string> list_obj_frames(const std::string& spec) {
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    std::vector<std::string> paths = list_files(fs::path(spec), spec, is_obj_name);
    if (paths.empty()) throw IoError(spec + ": no .obj files in this directory");
    return paths;
  }
  const fs::path p(spec);
  const fs::path dir = p.parent_path();
  const std::string pattern = p.filename().string();
  if (has_wildcard(dir.string()))
    throw InvalidInputError(spec + ": wildcards are only supported in the file-name part");
  if (!has_wildcard(pattern)) {
    if (fs::is_regular_file(p, ec)) return {spec};
    throw IoError(spec + ": no such file or directory");
  }
  std::vector<std::string> paths = list_files(
      dir, spec, [&](const std::string& name) { return glob_match(pattern, name); });
  if (paths.empty()) throw IoError(spec + ": no file matches this pattern");
  return paths;
}

Sequence read_obj_sequence(const std::string& spec) {
  const std::vector<std::string> files = list_obj_frames(spec);
  const auto frames = static_cast<Index>(files.size());
  std::vector<Eigen::MatrixXd> V(files.size());
  for_each_frame(frames, [&](Index t) {
    V[static_cast<std::size_t>(t)] = read_obj(files[static_cast<std::size_t>(t)]).V;
  });
  const Index n = V[0].rows();
  for (std::size_t t = 1; t < V.size(); ++t)
    if (V[t].rows() != n)
      throw FormatError(files[t], "has " + std::to_string(V[t].rows()) + " vertices, " +
                                      files[0] + " has " + std::to_string(n) +
                                      " (every frame must have the same vertices)");
  Sequence seq;
  seq.X.resize(n, 3 * frames);
  for (Index t = 0; t < frames; ++t) seq.frame(t) = V[static_cast<std::size_t>(t)];
  return seq;
}

void write_obj_sequence(const std::string& dir, MatrixCRef X, IndexMatrixCRef F,
                        const std::string& prefix) {
  if (X.cols() % 3 != 0)
    throw InvalidInputError(dir + ": X must be n by 3T, got " + std::to_string(X.cols()) +
                            " columns");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir + ": cannot create directory: " + ec.message());
  const Index frames = X.cols() / 3;
  // Zero-padded to at least 4 digits, so that plain sorting agrees too.
  const std::size_t width = std::max<std::size_t>(4, std::to_string(std::max<Index>(frames - 1, 0)).size());
  for_each_frame(frames, [&](Index t) {
    std::string number = std::to_string(t);
    number.insert(0, width - number.size(), '0');
    const std::string path = (fs::path(dir) / (prefix + "_" + number + ".obj")).string();
    write_obj(path, X.middleCols(3 * t, 3), F);
  });
}

}  // namespace cager
