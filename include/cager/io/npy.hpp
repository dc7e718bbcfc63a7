#pragma once
/// \file
/// NumPy `.npy` arrays (format versions 1.0, 2.0 and 3.0), 1-D or 2-D, C or
/// Fortran order, little- or big-endian; float64/float32/int32/int64/uint8... on read.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <memory>
#include <string>

namespace cager {

/// Reads a 1-D (as an n by 1 column) or 2-D numeric array into doubles.
/// dtypes: float32/64, (u)int8/16/32/64 and bool, either byte order.
/// NaN and infinities are returned as stored. Throws IoError if the file
/// cannot be read, FormatError on a bad magic or version, a header that is
/// not exactly NumPy's dict (`descr`, `fortran_order`, `shape`), an
/// unsupported dtype or rank, or data shorter or longer than the shape.
Eigen::MatrixXd read_npy(const std::string& path);

/// Reads an integer, bool or integral-valued float array into int32
/// (FormatError naming the element when a value is not an int32).
Eigen::MatrixXi read_npy_int(const std::string& path);

/// Writes a float64 C-order 2-D array (temporary file, then rename).
void write_npy(const std::string& path, MatrixCRef A);

/// A float64 C-order rows by cols array written a block of columns at a
/// time, in order (the columns of frames as an encode streams them): the
/// bytes write_npy writes for the whole array, put in place by commit() (a
/// temporary file until then, removed by a writer destroyed uncommitted).
class NpyColumnWriter {
 public:
  NpyColumnWriter(const std::string& path, Index rows, Index cols);
  ~NpyColumnWriter();
  NpyColumnWriter(const NpyColumnWriter&) = delete;
  NpyColumnWriter& operator=(const NpyColumnWriter&) = delete;
  /// The next columns (rows by k). InvalidInputError for a wrong row count
  /// or more columns than announced.
  void write(MatrixCRef columns);
  /// InvalidInputError when fewer columns than announced were written.
  void commit();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Writes an int32 C-order 2-D array (a column vector stays 2-D: n by 1).
void write_npy(const std::string& path, IndexMatrixCRef A);

}  // namespace cager
