#pragma once
/// \file
/// The one exception hierarchy of cager. Only `main` catches.

#include <cstddef>
#include <stdexcept>
#include <string>

namespace cager {

/// Base of every exception cager throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A precondition on the arguments of a function does not hold
/// (wrong shapes, NaN, out-of-range parameters, a cage that is not closed...).
class InvalidInputError : public Error {
 public:
  using Error::Error;
};

/// A file could not be opened, read, written or renamed.
class IoError : public Error {
 public:
  using Error::Error;
};

/// A file was read but its content is malformed. The message names the file
/// and, for text formats, the 1-based line.
class FormatError : public Error {
 public:
  FormatError(const std::string& file, std::size_t line, const std::string& what)
      : Error(compose(file, line, what)), file_(file), line_(line) {}
  FormatError(const std::string& file, const std::string& what) : FormatError(file, 0, what) {}

  const std::string& file() const noexcept { return file_; }
  /// 1-based line, or 0 for binary formats / whole-file errors.
  std::size_t line() const noexcept { return line_; }

 private:
  static std::string compose(const std::string& file, std::size_t line, const std::string& what) {
    std::string m = file;
    if (line > 0) m.append(":").append(std::to_string(line));
    m.append(": ").append(what);
    return m;
  }
  std::string file_;
  std::size_t line_;
};

/// A factorisation or iterative solve failed (singular, not converged).
class SolverError : public Error {
 public:
  using Error::Error;
};

/// The progress callback asked to stop.
class Cancelled : public Error {
 public:
  using Error::Error;
};

}  // namespace cager
