// Frame sources: any range of frames of an animation without reading the
// rest. The point caches are read by byte ranges through the readers' own
// decoding (io/point_cache.hpp), OBJ sequences file by file, glTF baked frame
// by frame from a model parsed once, so that every value and every error is
// that of read_sequence.

#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/obj_sequence.hpp>
#include <cager/io/pc2.hpp>

#include "internal/matrix_source.hpp"
#include "internal/parallel.hpp"
#include "internal/rows.hpp"
#include "io/file_util.hpp"
#include "io/point_cache.hpp"
#include "io/stream_internal.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace cager {
namespace {

using internal::check_frame_range;

/// PC2 or MDD: a header, then n xyz float32 triples per frame from `offset`.
class PointCacheSource final : public FrameSource {
 public:
  PointCacheSource(const std::string& path, bool mdd) : file_(path), big_(mdd) {
    if (mdd) {
      const internal::MddHeader header = internal::parse_mdd_header(file_);
      n_ = header.points;
      frames_ = header.frames;
      offset_ = 8 + 4 * static_cast<std::uint64_t>(header.frames);
      Sequence timing;
      internal::derive_mdd_timing(header.times, timing);
      fps_ = timing.fps;
      start_frame_ = timing.start_frame;
    } else {
      const Pc2Header header = internal::parse_pc2_header(file_);
      n_ = header.points;
      frames_ = header.samples;
      offset_ = internal::kPc2HeaderBytes;
      fps_ = kPc2SceneFps / static_cast<double>(header.sample_rate);
      start_frame_ = header.start_frame;
    }
  }
  Index points() const override { return n_; }
  void read_rows(Index first, Index count, IndexVectorCRef rows, Eigen::MatrixXd& out) override {
    check_frame_range(file_.path(), first, count, frames_);
    internal::check_rows(file_.path(), rows, n_);
    const std::uint64_t frame_bytes = static_cast<std::uint64_t>(n_) * 12;
    internal::read_xyz_rows(file_, offset_ + frame_bytes * static_cast<std::uint64_t>(first), n_, count, big_,
                            first, rows, out);
  }
  bool values_checked() const override { return true; }  // read_xyz_frames rejects a non-finite value
  Index frames() const override { return frames_; }
  double fps() const override { return fps_; }
  double start_frame() const override { return start_frame_; }
  std::string name() const override { return file_.path(); }
  void read(Index first, Index count, Eigen::MatrixXd& out) override {
    check_frame_range(file_.path(), first, count, frames_);
    const std::uint64_t frame_bytes = static_cast<std::uint64_t>(n_) * 12;
    internal::read_xyz_frames(file_, offset_ + frame_bytes * static_cast<std::uint64_t>(first), n_, count, big_,
                              first, out);
  }

 private:
  internal::InputFile file_;
  bool big_ = false;
  Index n_ = 0;
  Index frames_ = 0;
  std::uint64_t offset_ = 0;
  double fps_ = 24.0;
  double start_frame_ = 0.0;
};

/// One OBJ file per frame (list_obj_frames); the first is read at open for
/// the point count, each later one is checked against it.
class ObjFramesSource final : public FrameSource {
 public:
  explicit ObjFramesSource(const std::string& spec) : spec_(spec), files_(list_obj_frames(spec)) {
    first_ = read_obj(files_[0]).V;
  }
  Index points() const override { return first_.rows(); }
  bool values_checked() const override { return true; }  // read_obj rejects a non-finite coordinate
  Index frames() const override { return static_cast<Index>(files_.size()); }
  double fps() const override { return Sequence{}.fps; }
  double start_frame() const override { return Sequence{}.start_frame; }
  std::string name() const override { return spec_; }
  void read(Index first, Index count, Eigen::MatrixXd& out) override {
    check_frame_range(spec_, first, count, frames());
    const Index n = points();
    out.resize(n, 3 * count);
    // In parallel; the error of the earliest frame wins, whatever the threads.
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(count));
    internal::parallel_for_dynamic(count, 1, [&](std::ptrdiff_t k) {
      const Index t = first + static_cast<Index>(k);
      const std::string& file = files_[static_cast<std::size_t>(t)];
      try {
        if (t == 0) {
          out.middleCols(3 * k, 3) = first_;
          return;
        }
        const Eigen::MatrixXd V = read_obj(file).V;
        if (V.rows() != n)
          throw FormatError(file, "has " + std::to_string(V.rows()) + " vertices, " + files_[0] + " has " +
                                      std::to_string(n) + " (every frame must have the same vertices)");
        out.middleCols(3 * k, 3) = V;
      } catch (...) {
        errors[static_cast<std::size_t>(k)] = std::current_exception();
      }
    });
    for (const std::exception_ptr& e : errors)
      if (e) std::rethrow_exception(e);
  }

 private:
  std::string spec_;
  std::vector<std::string> files_;
  Eigen::MatrixXd first_;
};

/// A glTF animation parsed at open and baked a chunk at a time.
class GltfSource final : public FrameSource {
 public:
  GltfSource(const std::string& path, const SequenceReadOptions& options) : path_(path) {
    if (!(std::isfinite(options.gltf_fps) && options.gltf_fps > 0.0))
      throw InvalidInputError(path + ": the baking rate must be finite and positive");
    baker_ = internal::open_gltf_baker(path, options.gltf_fps, options.gltf_animation);
  }
  Index points() const override { return baker_->points(); }
  Index frames() const override { return baker_->frames(); }
  double fps() const override { return baker_->fps(); }
  double start_frame() const override { return baker_->start_frame(); }
  std::string name() const override { return path_; }
  void read(Index first, Index count, Eigen::MatrixXd& out) override {
    check_frame_range(path_, first, count, frames());
    baker_->bake(first, count, out);
  }

 private:
  std::string path_;
  std::unique_ptr<internal::GltfFrameBaker> baker_;
};

}  // namespace

void FrameSource::read_rows(Index first, Index count, IndexVectorCRef rows, Eigen::MatrixXd& out) {
  internal::check_rows(name(), rows, points());
  Eigen::MatrixXd all;
  read(first, count, all);
  if (!values_checked()) require_finite(all, name());
  out = internal::gather_rows(all, rows);
}

std::unique_ptr<FrameSource> open_frame_source(const std::string& path, const SequenceReadOptions& options) {
  const std::string ext = internal::extension_of(path);
  if (ext == "pc2") return std::make_unique<PointCacheSource>(path, false);
  if (ext == "mdd") return std::make_unique<PointCacheSource>(path, true);
  if (ext == "gltf" || ext == "glb") return std::make_unique<GltfSource>(path, options);
  return std::make_unique<ObjFramesSource>(path);
}

std::unique_ptr<FrameSource> sequence_frame_source(const Sequence& sequence, std::string name) {
  return std::make_unique<internal::MatrixFrameSource>(sequence.X, sequence.fps, sequence.start_frame,
                                                       std::move(name));
}

}  // namespace cager
