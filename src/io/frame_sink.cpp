// Frame sinks: an output written a chunk of frames at a time. The point
// caches are written as they come (the header first: the frame count is
// announced), through a temporary file renamed at commit; OBJ frames go to a
// staging folder moved in place at commit; glTF is buffered (see
// frame_stream.hpp). Every byte is the one write_sequence writes.

#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include "internal/atomic_file.hpp"
#include "internal/parallel.hpp"
#include "io/file_util.hpp"
#include "io/gltf_stream.hpp"
#include "io/point_cache.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace cager {
namespace {
namespace fs = std::filesystem;

constexpr double kFloatMax = std::numeric_limits<float>::max();

/// What every sink checks of each chunk and at commit.
class CountingSink : public FrameSink {
 protected:
  CountingSink(std::string path, const FrameSinkInfo& info) : path_(std::move(path)), info_(info) {
    if (info.points < 0 || info.frames < 0)
      throw InvalidInputError(path_ + ": negative point or frame count");
  }
  /// Checks the shape of `frames` and the count so far; returns their number.
  Index accept(MatrixCRef frames) {
    if (frames.rows() != info_.points || frames.cols() % 3 != 0)
      throw InvalidInputError(path_ + ": frames must be " + std::to_string(info_.points) + " by 3k, got " +
                              std::to_string(frames.rows()) + " by " + std::to_string(frames.cols()));
    const Index k = frames.cols() / 3;
    if (k > info_.frames - written_)
      throw InvalidInputError(path_ + ": more than the " + std::to_string(info_.frames) + " frames announced");
    written_ += k;
    return k;
  }
  void check_complete() const {
    if (written_ != info_.frames)
      throw InvalidInputError(path_ + ": " + std::to_string(written_) + " frames written, " +
                              std::to_string(info_.frames) + " announced");
  }
  Index written() const { return written_; }

  std::string path_;
  FrameSinkInfo info_;

 private:
  Index written_ = 0;
};

/// PC2 (little-endian, start frame and sample rate) or MDD (big-endian, a
/// time per frame): the header at open, the frames as they come.
class PointCacheSink final : public CountingSink {
 public:
  PointCacheSink(const std::string& path, const FrameSinkInfo& info, bool mdd, const std::vector<double>& times)
      : CountingSink(path, info), big_(mdd), times_(mdd ? times : std::vector<double>{}) {
    const bool given_times = !times_.empty();
    if (given_times && static_cast<Index>(times_.size()) != info.frames)
      throw InvalidInputError(path + ": " + std::to_string(times_.size()) + " frame times for " +
                              std::to_string(info.frames) + " frames");
    if (!given_times && !(std::isfinite(info.fps) && info.fps > 0.0))
      throw InvalidInputError(path + ": fps must be finite and positive");
    constexpr Index kMax = 2147483647;
    if (info.points > kMax || info.frames > kMax)
      throw InvalidInputError(path + ": too many points or frames for 32-bit counts");
    const std::string head = mdd ? mdd_header(info) : pc2_header(info);
    file_.emplace(path);
    file_->stream().write(head.data(), static_cast<std::streamsize>(head.size()));
  }
  void write(MatrixCRef frames) override {
    internal::check_point_cache_input(path_, frames);
    const Index k = accept(frames);
    std::vector<unsigned char> frame(static_cast<std::size_t>(frames.rows()) * 12);
    for (Index t = 0; t < k; ++t) {
      internal::encode_xyz_frame(frames, t, big_, frame.data());
      file_->stream().write(reinterpret_cast<const char*>(frame.data()), static_cast<std::streamsize>(frame.size()));
    }
  }
  void commit() override {
    check_complete();
    file_->commit();
  }

 private:
  std::string pc2_header(const FrameSinkInfo& info) const {
    const double sample_rate = kPc2SceneFps / info.fps;
    if (!(std::isfinite(info.start_frame) && std::abs(info.start_frame) <= kFloatMax))
      throw InvalidInputError(path_ + ": start frame must be finite");
    if (!(std::isfinite(sample_rate) && sample_rate > 0.0 && sample_rate <= kFloatMax &&
          static_cast<float>(sample_rate) > 0.0f))
      throw InvalidInputError(path_ + ": sample rate must be finite and positive");
    const char magic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
    std::string head(magic, sizeof magic);
    internal::append<std::int32_t>(head, 1, false);
    internal::append<std::int32_t>(head, static_cast<std::int32_t>(info.points), false);
    internal::append<float>(head, static_cast<float>(info.start_frame), false);
    internal::append<float>(head, static_cast<float>(sample_rate), false);
    internal::append<std::int32_t>(head, static_cast<std::int32_t>(info.frames), false);
    return head;
  }
  std::string mdd_header(const FrameSinkInfo& info) const {
    const bool given_times = !times_.empty();
    if (!given_times && !std::isfinite(info.start_frame))
      throw InvalidInputError(path_ + ": start frame must be finite");
    std::string head;
    internal::append<std::int32_t>(head, static_cast<std::int32_t>(info.frames), true);
    internal::append<std::int32_t>(head, static_cast<std::int32_t>(info.points), true);
    for (Index t = 0; t < info.frames; ++t) {
      const double time = given_times ? times_[static_cast<std::size_t>(t)]
                                      : (info.start_frame + static_cast<double>(t)) / info.fps;
      if (!(std::isfinite(time) && std::abs(time) <= kFloatMax))
        throw InvalidInputError(path_ + ": frame times must be finite float32 values");
      internal::append<float>(head, static_cast<float>(time), true);
    }
    return head;
  }

  bool big_ = false;
  std::vector<double> times_;  // MDD: the given frame times, if any
  std::optional<internal::AtomicOutputFile> file_;
};

/// OBJ frames `frame_NNNN.obj` into a staging folder beside the target,
/// moved in place at commit (the folder renamed when the target does not
/// exist, else each file renamed into it, as write_obj_sequence overwrites).
class ObjFramesSink final : public CountingSink {
 public:
  ObjFramesSink(const std::string& path, const FrameSinkInfo& info, IndexMatrixCRef F)
      : CountingSink(path, info), F_(F) {
    std::string dir = path;
    while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
    dir_ = dir;
    staging_ = dir + ".staging." + std::to_string(::getpid());
    std::error_code ec;
    if (dir_.has_parent_path()) fs::create_directories(dir_.parent_path(), ec);
    if (!ec) {
      fs::remove_all(staging_, ec);
      fs::create_directories(staging_, ec);
    }
    if (ec) throw IoError(path + ": cannot create directory: " + ec.message());
    width_ = std::max<std::size_t>(4, std::to_string(std::max<Index>(info.frames - 1, 0)).size());
  }
  ~ObjFramesSink() override {
    std::error_code ec;
    if (!committed_) fs::remove_all(staging_, ec);
  }
  void write(MatrixCRef frames) override {
    const Index first = written();
    const Index k = accept(frames);
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(k));
    internal::parallel_for_dynamic(k, 1, [&](std::ptrdiff_t i) {
      try {
        write_obj(frame_path(staging_, first + static_cast<Index>(i)), frames.middleCols(3 * i, 3), F_);
      } catch (...) {
        errors[static_cast<std::size_t>(i)] = std::current_exception();
      }
    });
    for (const std::exception_ptr& e : errors)
      if (e) std::rethrow_exception(e);
  }
  void commit() override {
    check_complete();
    std::error_code ec;
    if (!fs::exists(dir_, ec)) {
      fs::rename(staging_, dir_, ec);
    } else {
      for (Index t = 0; t < info_.frames && !ec; ++t) fs::rename(frame_path(staging_, t), frame_path(dir_, t), ec);
      if (!ec) fs::remove_all(staging_, ec);
    }
    if (ec) throw IoError(path_ + ": cannot move the frames in place: " + ec.message());
    committed_ = true;
  }

 private:
  std::string frame_path(const fs::path& dir, Index t) const {
    std::string number = std::to_string(t);
    number.insert(0, width_ - number.size(), '0');
    return (dir / ("frame_" + number + ".obj")).string();
  }

  Eigen::MatrixXi F_;
  fs::path dir_;
  fs::path staging_;
  std::size_t width_ = 4;
  bool committed_ = false;
};

/// glTF and GLB: the frames' targets go to a temporary file as they come;
/// the file is written at commit (gltf_stream.hpp).
class GltfSink final : public CountingSink {
 public:
  GltfSink(const std::string& path, const FrameSinkInfo& info, IndexMatrixCRef F)
      : CountingSink(path, info), writer_(path, info.points, info.frames, info.fps, info.start_frame, F, {}) {}
  void write(MatrixCRef frames) override {
    accept(frames);
    writer_.write(frames);
  }
  void commit() override {
    check_complete();
    writer_.commit();
  }

 private:
  internal::GltfFrameWriter writer_;
};

}  // namespace

std::unique_ptr<FrameSink> open_frame_sink(const std::string& path, const FrameSinkInfo& info, IndexMatrixCRef F) {
  return open_frame_sink(path, info, F, {});
}

std::unique_ptr<FrameSink> open_frame_sink(const std::string& path, const FrameSinkInfo& info, IndexMatrixCRef F,
                                           const std::vector<double>& frame_times) {
  if (check_sequence_output_path(path)) return std::make_unique<ObjFramesSink>(path, info, F);
  const std::string ext = internal::extension_of(path);
  if (ext == "pc2") return std::make_unique<PointCacheSink>(path, info, false, frame_times);
  if (ext == "mdd") return std::make_unique<PointCacheSink>(path, info, true, frame_times);
  return std::make_unique<GltfSink>(path, info, F);
}

}  // namespace cager
