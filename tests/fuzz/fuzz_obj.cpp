// Fuzz target for the OBJ reader: any input is either a FormatError or a mesh
// whose faces index existing vertices and whose coordinates are finite.

#include <cager/errors.hpp>
#include <cager/io/obj.hpp>

#include "fuzz/fuzz_common.hpp"

namespace cager::fuzz {

bool fuzz_obj(const std::uint8_t* data, std::size_t size) {
  const TempInput input(data, size, ".obj");
  try {
    const Mesh m = read_obj(input.path());
    require(m.V.cols() == 3 && m.F.cols() == 3, "OBJ shapes");
    require(m.V.allFinite(), "OBJ coordinates finite");
    require(m.F.size() == 0 || (m.F.minCoeff() >= 0 && m.F.maxCoeff() < m.V.rows()),
            "OBJ face indices in range");
  } catch (const cager::Error&) {
    return false;  // rejected: the expected outcome for most mutated inputs
  }
  return true;
}

}  // namespace cager::fuzz

#ifndef CAGER_FUZZ_DRIVER
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cager::fuzz::fuzz_obj(data, size);
  return 0;
}
#endif
