// Fuzz target for the .cager decoder. Every input is decoded twice: with
// checksums, as users decode, and without, so that mutations reach the
// section parsers behind the CRCs. An input the checked decoder accepts must
// decode identically unchecked; an accepted archive must be consistent
// (shapes, index ranges, finite values) whatever its bytes.

#include <cager/codec/cager_file.hpp>
#include <cager/errors.hpp>

#include "fuzz/fuzz_common.hpp"

#include <string_view>

namespace cager::fuzz {

namespace {

void check_consistent(const CagerArchive& a) {
  require(a.reference_points.cols() == 3 && a.reference_points.rows() > 0, "cager points shape");
  require(a.reference_points.allFinite() && a.cage_vertices.allFinite() && a.cages.allFinite(),
          "cager values finite");
  require(a.reference_faces.size() == 0 ||
              (a.reference_faces.minCoeff() >= 0 && a.reference_faces.maxCoeff() < a.reference_points.rows()),
          "cager face indices in range");
  require(a.cage_faces.minCoeff() >= 0 && a.cage_faces.maxCoeff() < a.cage_vertices.rows(),
          "cager cage indices in range");
  const Index nv = a.cage_vertices.rows();
  require(a.cages.rows() == nv ||
              (a.coordinates.system == CoordinateSystem::green && a.cages.rows() == nv + a.cage_faces.rows()),
          "cager unknown count");
  require(a.cages.cols() > 0 && a.cages.cols() % 3 == 0, "cager frames shape");
  require(a.reference_frame >= 0 && a.reference_frame < a.cages.cols() / 3, "cager reference frame");
  require(a.fps > 0 && a.coordinates.harmonic.resolution >= 1, "cager parameters");
}

}  // namespace

bool fuzz_cager(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  // small enough that a lying count is refused rather than allocated
  const std::size_t budget = std::size_t{1} << 26;
  bool checked = false;
  CagerArchive first;
  try {
    first = unpack_cager(bytes, "fuzz.cager", {.max_decoded_bytes = budget});
    checked = true;
    check_consistent(first);
  } catch (const cager::Error&) {
  }
  try {
    const CagerArchive a =
        unpack_cager(bytes, "fuzz.cager", {.verify_checksums = false, .max_decoded_bytes = budget});
    check_consistent(a);
    const CagerInfo info =
        describe_cager(bytes, "fuzz.cager", {.verify_checksums = false, .max_decoded_bytes = budget});
    require(info.frames == a.cages.cols() / 3 && info.points == a.reference_points.rows(), "cager info");
    if (checked)
      require(a.cages == first.cages && a.reference_points == first.reference_points &&
                  a.reference_faces == first.reference_faces,
              "cager checked and unchecked decodes agree");
    // what was accepted must pack again and decode to the same mesh
    const CagerArchive again = unpack_cager(pack_cager(a, {.bits = info.bits, .zstd_level = 1}), "repacked");
    require(again.reference_points == a.reference_points && again.reference_faces == a.reference_faces &&
                again.cage_vertices == a.cage_vertices,
            "cager repack keeps the mesh");
  } catch (const cager::Error&) {
    require(!checked, "cager accepted with checksums but rejected without");
    return false;
  }
  return true;
}

}  // namespace cager::fuzz

#ifndef CAGER_FUZZ_DRIVER
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cager::fuzz::fuzz_cager(data, size);
  return 0;
}
#endif
