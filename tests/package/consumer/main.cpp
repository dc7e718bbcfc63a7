// Encodes the built-in animated bar with an installed cager and checks what
// comes back: the shapes, the encode's own error against one recomputed here
// from a decode, a .cager round trip (zstd and meshoptimizer inside), the
// README's snippet on files written here, and the same encode run from a
// shared object. Exits non-zero when a check fails.
// Usage: consumer SCRATCH_DIR (where the snippet's files are written)
#include <cager/codec/cager_file.hpp>
#include <cager/demo.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>

#include <Eigen/Core>

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

// cager::cager's usage requirements pin Eigen's alignment for every user.
static_assert(EIGEN_MAX_STATIC_ALIGN_BYTES == 32 && EIGEN_MAX_ALIGN_BYTES == 32,
              "cager::cager should pin Eigen's alignment to 32 bytes");

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
  std::printf("%s %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}

constexpr long kFrames = 8;

// The README's library snippet, as it is there.
cager::EncodeResult readme_snippet() {
  const cager::Mesh cage = cager::read_obj("cage.obj");
  const cager::Sequence seq = cager::read_pc2("animation.pc2");   // #P by 3T
  const cager::EncodeResult r = cager::encode(seq, cage.V, cage.F); // MVC, MaxVol, spectral, corrections
  // r.cages: m by 3T, frame t in columns [3t, 3t+3); r.corrections: the sparse
  // coordinate changes every decoder applies; r.measures: every measure
  return r;
}

int run(const std::string& scratch) {
  const cager::DemoScene scene =
      cager::make_demo_scene({.frames = kFrames, .resolution = 12, .cage_segments = 4});
  const cager::Mesh& cage = scene.cage;
  const cager::EncodeResult r = cager::encode(scene.sequence, cage.V, cage.F);
  check(r.cages.rows() == cage.V.rows() && r.cages.cols() == 3 * kFrames,
        "encode: one cage of " + std::to_string(cage.V.rows()) + " vertices per frame");
  const double l2_max = r.measures.l2_max;

  // The error again, from this side: decode every frame and compare; and the
  // motion itself (every frame against the reference), which the cages must
  // follow far closer than a cage that stays put.
  const Eigen::MatrixXd P_R = scene.sequence.frame(0);
  const Eigen::MatrixXd X = cager::decode(P_R, cage.V, cage.F, r.cages, {}, std::nullopt, r.corrections);
  const double diagonal = cager::bounding_box_diagonal(P_R);
  const auto rms = [&](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
    return std::sqrt((A - B).rowwise().squaredNorm().mean()) / diagonal;
  };
  double worst = 0, motion = 0;
  for (long t = 0; t < kFrames; ++t) {
    worst = std::max(worst, rms(X.middleCols(3 * t, 3), scene.sequence.frame(t)));
    motion = std::max(motion, rms(P_R, scene.sequence.frame(t)));
  }
  check(std::isfinite(l2_max) && l2_max > 0 && l2_max < 0.1 * motion,
        "encode: L2 max " + std::to_string(l2_max) + " of the diagonal, under a tenth of the motion's " +
            std::to_string(motion));
  check(std::abs(worst - l2_max) <= 1e-9 * l2_max,
        "decode: L2 max recomputed here " + std::to_string(worst) + " equals encode's");

  // A .cager file in memory and back.
  cager::CagerArchive archive;
  archive.reference_points = P_R;
  archive.reference_faces = scene.shape.F;
  archive.cage_vertices = cage.V;
  archive.cage_faces = cage.F;
  archive.cages = r.cages;
  archive.corrections = r.corrections;
  const std::string bytes = cager::pack_cager(archive);
  const cager::CagerArchive back = cager::unpack_cager(bytes, "in-memory");
  check(back.reference_points == archive.reference_points && back.reference_faces == archive.reference_faces &&
            back.cage_vertices == archive.cage_vertices && back.cage_faces == archive.cage_faces,
        ".cager: " + std::to_string(bytes.size()) + " bytes, mesh and cage back bit-exactly");
  const double step = (r.cages.maxCoeff() - r.cages.minCoeff()) / 4095.0;  // 12 bits over the widest range
  check(back.cages.rows() == r.cages.rows() && back.cages.cols() == r.cages.cols() &&
            (back.cages - r.cages).cwiseAbs().maxCoeff() <= step,
        ".cager: cages back within one quantisation step");

  // The README's snippet, on the same scene written as OBJ and PC2 (float32).
  cager::write_obj(scratch + "/cage.obj", cage.V, cage.F);
  cager::write_pc2(scratch + "/animation.pc2", scene.sequence.X);
  if (chdir(scratch.c_str()) != 0) throw std::runtime_error("cannot enter " + scratch);
  const cager::EncodeResult from_files = readme_snippet();
  check(from_files.cages.rows() == r.cages.rows() && from_files.cages.cols() == r.cages.cols() &&
            std::abs(from_files.measures.l2_max - l2_max) <= 0.05 * l2_max,
        "README snippet: L2 max " + std::to_string(from_files.measures.l2_max) +
            " from the files, within 5% of the in-memory encode's (float32 frames move some points across "
            "the corrections' threshold)");

  // The static library inside a shared object (position-independent code).
  void* module = dlopen(CONSUMER_MODULE_PATH, RTLD_NOW | RTLD_LOCAL);
  check(module != nullptr, module ? "module: loaded" : std::string("module: ") + dlerror());
  if (module) {
    using Fn = double (*)(long);
    const auto fn = reinterpret_cast<Fn>(dlsym(module, "consumer_module_l2_max"));
    check(fn != nullptr, "module: found its entry point");
    if (fn) {
      const double module_l2 = fn(kFrames);
      check(module_l2 == l2_max, "module: the same L2 max " + std::to_string(module_l2));
    }
    dlclose(module);
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer SCRATCH_DIR\n");
    return 2;
  }
  try {
    return run(argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
