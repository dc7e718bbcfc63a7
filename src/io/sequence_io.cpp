// The container is chosen from the path alone (its extension, else it is a
// directory or glob of OBJ frames), so the same path means the same format
// for reading and for writing.

#include <cager/errors.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/mdd.hpp>
#include <cager/io/obj_sequence.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>

#include "io/file_util.hpp"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <string>

namespace cager {
namespace {

enum class Container { kPc2, kMdd, kGltf, kObjFrames, kUnknown };

/// kUnknown: an extension no format has (reading treats it as a glob of OBJ
/// frames, writing refuses it).
Container container_of(const std::string& path) {
  const std::string ext = internal::extension_of(path);
  if (ext.empty()) return Container::kObjFrames;
  if (ext == "pc2") return Container::kPc2;
  if (ext == "mdd") return Container::kMdd;
  if (ext == "gltf" || ext == "glb") return Container::kGltf;
  return Container::kUnknown;
}

}  // namespace

bool is_gltf_path(const std::string& path) { return container_of(path) == Container::kGltf; }

bool check_sequence_output_path(const std::string& path) {
  if (path.empty()) throw InvalidInputError("empty output path (" + std::string(kSequenceOutputFormats) + ")");
  if (path.back() == '/' || std::filesystem::is_directory(path)) return true;
  const Container c = container_of(path);
  if (c == Container::kUnknown)
    throw InvalidInputError(path + ": unknown output format ." + internal::extension_of(path) + "; supported: " +
                            kSequenceOutputFormats);
  return c == Container::kObjFrames;
}

Sequence read_sequence(const std::string& path, const SequenceReadOptions& options) {
  switch (container_of(path)) {
    case Container::kPc2: return read_pc2(path);
    case Container::kMdd: return read_mdd(path);
    case Container::kGltf:
      if (!(std::isfinite(options.gltf_fps) && options.gltf_fps > 0.0))
        throw InvalidInputError(path + ": the baking rate must be finite and positive");
      return read_gltf(path, {.fps = options.gltf_fps, .animation = options.gltf_animation}).sequence;
    case Container::kObjFrames:
    case Container::kUnknown: break;
  }
  return read_obj_sequence(path);
}

void write_sequence(const std::string& path, const Sequence& seq, IndexMatrixCRef F) {
  if (check_sequence_output_path(path)) return write_obj_sequence(path, seq.X, F);
  switch (container_of(path)) {
    case Container::kPc2:
      // PC2 counts time in scene frames: a sample every 24 / fps of them (see read_pc2).
      if (!(std::isfinite(seq.fps) && seq.fps > 0.0))
        throw InvalidInputError(path + ": fps must be finite and positive");
      return write_pc2(path, seq.X, seq.start_frame, kPc2SceneFps / seq.fps);
    case Container::kMdd: return write_mdd(path, seq.X, seq.fps, seq.start_frame);
    case Container::kGltf: return write_gltf(path, seq, F);
    case Container::kObjFrames:
    case Container::kUnknown: break;
  }
  write_obj_sequence(path, seq.X, F);
}

bool is_float32_rounding(MatrixCRef frame, MatrixCRef exact) {
  if (frame.rows() != exact.rows() || frame.cols() != exact.cols()) return false;
  constexpr double kHalfUlp = 1.0 / (1 << 23);  // float32: 24-bit significand, so 2^-24 rounds; allow 2^-23
  for (Index j = 0; j < frame.cols(); ++j)
    for (Index i = 0; i < frame.rows(); ++i) {
      const double e = exact(i, j), f = frame(i, j);
      if (!(std::abs(f - e) <= kHalfUlp * std::abs(e) + 1e-37)) return false;
    }
  return true;
}

bool use_exact_reference(Sequence& sequence, MatrixCRef V, Index reference) {
  if (reference < 0 || reference >= sequence.frames()) return false;
  if (!is_float32_rounding(sequence.frame(reference), V)) return false;
  sequence.frame(reference) = V;
  return true;
}

}  // namespace cager
