// Fuzz target for the glTF reader and baker: an accepted file bakes to
// finite positions with faces indexing them.

#include <cager/errors.hpp>
#include <cager/io/gltf.hpp>

#include "fuzz/fuzz_common.hpp"

#include <string_view>

namespace cager::fuzz {

bool fuzz_gltf(const std::uint8_t* data, std::size_t size) {
  try {
    // the animation's own length (so mutated key times reach the frame count),
    // under a small bake budget: a lying key time must be refused, not baked
    const GltfAnimation a = parse_gltf(std::string_view(reinterpret_cast<const char*>(data), size),
                                       "fuzz.gltf", {.fps = 4.0, .max_frames = 64, .max_bake_bytes = 1 << 22});
    require(a.sequence.X.allFinite(), "glTF positions finite");
    require(a.sequence.frames() >= 1 && a.sequence.frames() <= 64 && a.sequence.points() == a.mesh.V.rows(),
            "glTF shapes");
    require(a.mesh.F.size() == 0 || (a.mesh.F.minCoeff() >= 0 && a.mesh.F.maxCoeff() < a.mesh.V.rows()),
            "glTF face indices in range");
  } catch (const cager::Error&) {
    return false;
  }
  return true;
}

}  // namespace cager::fuzz

#ifndef CAGER_FUZZ_DRIVER
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cager::fuzz::fuzz_gltf(data, size);
  return 0;
}
#endif
