// Fuzz target for the NPY reader: an accepted array has a shape that fits the
// bytes, and the int reader agrees with the double reader where it accepts.

#include <cager/errors.hpp>
#include <cager/io/npy.hpp>

#include "fuzz/fuzz_common.hpp"

namespace cager::fuzz {

bool fuzz_npy(const std::uint8_t* data, std::size_t size) {
  const TempInput input(data, size, ".npy");
  Eigen::MatrixXd A;
  try {
    A = read_npy(input.path());
    require(static_cast<std::uint64_t>(A.size()) <= size, "NPY size within the file");
  } catch (const cager::Error&) {
    return false;
  }
  try {
    const Eigen::MatrixXi B = read_npy_int(input.path());
    require(B.rows() == A.rows() && B.cols() == A.cols(), "NPY int shape");
    require(B.cast<double>() == A, "NPY int values");
  } catch (const cager::Error&) {
    // Not integral: fine, the double read was accepted.
  }
  return true;
}

}  // namespace cager::fuzz

#ifndef CAGER_FUZZ_DRIVER
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cager::fuzz::fuzz_npy(data, size);
  return 0;
}
#endif
