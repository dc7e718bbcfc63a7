// Fuzz target for the PC2 reader: the header, the whole file and a streamed
// frame range must agree on accepted inputs, and the values must be finite.

#include <cager/errors.hpp>
#include <cager/io/pc2.hpp>

#include "fuzz/fuzz_common.hpp"

namespace cager::fuzz {

bool fuzz_pc2(const std::uint8_t* data, std::size_t size) {
  const TempInput input(data, size, ".pc2");
  try {
    const Pc2Header h = read_pc2_header(input.path());
    require(32 + std::uint64_t(h.points) * std::uint64_t(h.samples) * 12 == size, "PC2 size");
    const Sequence seq = read_pc2(input.path());
    require(seq.points() == h.points && seq.frames() == h.samples, "PC2 counts");
    // (Eigen visits every column even of a matrix without rows: a valid file
    // of 0 points may announce 2^31 - 1 samples, so check only what exists)
    require(seq.X.size() == 0 || seq.X.allFinite(), "PC2 values finite");
    if (h.samples > 0) {
      const Index last = h.samples - 1;
      require(read_pc2_frames(input.path(), last, 1) == seq.frame(last), "PC2 streamed frame");
    }
  } catch (const cager::Error&) {
    return false;
  }
  return true;
}

}  // namespace cager::fuzz

#ifndef CAGER_FUZZ_DRIVER
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cager::fuzz::fuzz_pc2(data, size);
  return 0;
}
#endif
