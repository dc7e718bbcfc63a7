#pragma once
/// \file
/// NumPy `.npy` arrays (format versions 1.0, 2.0 and 3.0), 1-D or 2-D, C or
/// Fortran order, little- or big-endian; float64/float32/int32/int64/uint8... on read.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <string>

namespace cager {

/// Reads a 1-D (as a column) or 2-D numeric array into doubles.
/// Throws FormatError on a bad magic, header, dtype or a truncated file.
Eigen::MatrixXd read_npy(const std::string& path);

/// Reads an integer (or integral-valued float) array into int32.
Eigen::MatrixXi read_npy_int(const std::string& path);

/// Writes a float64 C-order 2-D array (temporary file, then rename).
void write_npy(const std::string& path, MatrixCRef A);

/// Writes an int32 C-order 2-D array (a column vector stays 2-D: n by 1).
void write_npy(const std::string& path, IndexMatrixCRef A);

}  // namespace cager
