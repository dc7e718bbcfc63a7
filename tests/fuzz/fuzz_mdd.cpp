// Fuzz target for the MDD reader: accepted inputs have one finite time per
// frame, finite values, and a size that matches the counts.

#include <cager/errors.hpp>
#include <cager/io/mdd.hpp>

#include "fuzz/fuzz_common.hpp"

#include <cmath>

namespace cager::fuzz {

bool fuzz_mdd(const std::uint8_t* data, std::size_t size) {
  const TempInput input(data, size, ".mdd");
  try {
    const MddContent c = read_mdd_with_times(input.path());
    const Sequence& s = c.sequence;
    require(static_cast<Index>(c.times.size()) == s.frames(), "MDD one time per frame");
    require(8 + std::uint64_t(s.frames()) * (4 + 12 * std::uint64_t(s.points())) == size, "MDD size");
    require(s.X.allFinite(), "MDD values finite");
    require(std::isfinite(s.fps) && s.fps > 0 && std::isfinite(s.start_frame), "MDD timing");
  } catch (const cager::Error&) {
    return false;
  }
  return true;
}

}  // namespace cager::fuzz

#ifndef CAGER_FUZZ_DRIVER
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cager::fuzz::fuzz_mdd(data, size);
  return 0;
}
#endif
