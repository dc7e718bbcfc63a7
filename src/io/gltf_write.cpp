// Writing a sequence as a morph-target glTF animation: one target per frame,
// one key per frame whose weights select that frame's target, frame by frame
// (gltf_stream.hpp).

#include <cager/io/gltf.hpp>

#include <cager/errors.hpp>

#include "internal/atomic_file.hpp"
#include "io/gltf_stream.hpp"

#include <nlohmann/json.hpp>


#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

// tinygltf is a shared library on Debian: its implementation is not compiled
// here. Its base64 encoder (the one it embeds buffers with) is declared only
// in the implementation part of the header, so it is declared here.
namespace tinygltf {
std::string base64_encode(unsigned char const* bytes, unsigned int len);
}  // namespace tinygltf

namespace cager {
namespace internal {
namespace {

constexpr int kFloat = 5126, kUnsignedInt = 5125;         // accessor component types
constexpr int kArrayBuffer = 34962, kElementArray = 34963;  // buffer view targets

/// The bytes of the buffer, in order, to one sink: raw (GLB) or base64
/// (.gltf data URI; tinygltf's encoder on whole 3-byte groups, the rest
/// carried to the next piece).
class BufferOut {
 public:
  BufferOut(std::ostream& out, bool base64) : out_(out), base64_(base64) {}
  void put(const void* bytes, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(bytes);
    if (!base64_) {
      out_.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(size));
      return;
    }
    carry_.insert(carry_.end(), p, p + size);
    if (carry_.size() >= (std::size_t{1} << 20)) flush(carry_.size() / 3 * 3);
  }
  void finish() {
    if (base64_) flush(carry_.size());
  }

 private:
  void flush(std::size_t n) {
    if (n == 0) return;
    out_ << tinygltf::base64_encode(carry_.data(), static_cast<unsigned int>(n));
    carry_.erase(carry_.begin(), carry_.begin() + static_cast<std::ptrdiff_t>(n));
  }
  std::ostream& out_;
  bool base64_;
  std::vector<unsigned char> carry_;
};

std::array<float, 6> empty_bounds() {
  const float inf = std::numeric_limits<float>::infinity();
  return {inf, inf, inf, -inf, -inf, -inf};
}

void widen(std::array<float, 6>& b, const float* xyz) {
  for (int k = 0; k < 3; ++k) {
    b[static_cast<std::size_t>(k)] = std::min(b[static_cast<std::size_t>(k)], xyz[k]);
    b[static_cast<std::size_t>(k + 3)] = std::max(b[static_cast<std::size_t>(k + 3)], xyz[k]);
  }
}

nlohmann::json bounds_json(const std::array<float, 6>& b, int from) {
  return {static_cast<double>(b[static_cast<std::size_t>(from)]), static_cast<double>(b[static_cast<std::size_t>(from + 1)]),
          static_cast<double>(b[static_cast<std::size_t>(from + 2)])};
}

float key_time(double start_frame, double fps, Index t) {
  return static_cast<float>((start_frame + static_cast<double>(t)) / fps);
}

void copy_file_to(const std::string& path, BufferOut& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot read back the glTF targets written so far");
  std::vector<char> chunk(std::size_t{3} << 20);
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    if (in.gcount() > 0) out.put(chunk.data(), static_cast<std::size_t>(in.gcount()));
  }
}

}  // namespace

GltfFrameWriter::GltfFrameWriter(std::string path, Index points, Index frames, double fps, double start_frame,
                                 IndexMatrixCRef F, const GltfWriteOptions& options)
    : path_(std::move(path)), points_(points), frames_(frames), fps_(fps), start_frame_(start_frame), F_(F),
      options_(options) {
  if (points < 1 || frames < 1) throw InvalidInputError("write_gltf: the sequence must be n by 3T with n, T >= 1");
  if (F.size() > 0 && (F.cols() != 3 || F.minCoeff() < 0 || F.maxCoeff() >= points))
    throw InvalidInputError("write_gltf: faces must be #F by 3 indices into the points");
  if (!(fps > 0) || !std::isfinite(fps) || !std::isfinite(start_frame))
    throw InvalidInputError("write_gltf: fps must be positive and start frame finite");
  for (Index t = 1; t < frames; ++t)
    if (!(key_time(start_frame, fps, t) > key_time(start_frame, fps, t - 1)))
      throw InvalidInputError("write_gltf: frame times are not distinct in float32");
  glb_ = options.container == GltfWriteOptions::Container::glb;
  if (options.container == GltfWriteOptions::Container::from_extension) {
    std::string ext = std::filesystem::path(path_).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    glb_ = ext == ".glb";
  }
  // A GLB's lengths are 32-bit: refused before any frame is written (the
  // JSON, a few hundred bytes per frame, is checked again at commit).
  const double n = static_cast<double>(points), T = static_cast<double>(frames);
  if (glb_ && 12.0 * n + 12.0 * static_cast<double>(F.rows()) + 12.0 * n * T + 4.0 * T + 4.0 * T * T > 4294967295.0)
    throw InvalidInputError(path_ + ": over 4 GiB, more than a GLB can hold (write .gltf)");
  targets_ = std::make_unique<AtomicOutputFile>(path_ + ".targets");
  bounds_.reserve(static_cast<std::size_t>(frames));
}

GltfFrameWriter::~GltfFrameWriter() = default;

void GltfFrameWriter::write(MatrixCRef frames) {
  if (frames.rows() != points_ || frames.cols() % 3 != 0)
    throw InvalidInputError(path_ + ": frames must be " + std::to_string(points_) + " by 3k, got " +
                            std::to_string(frames.rows()) + " by " + std::to_string(frames.cols()));
  if (frames.cols() / 3 > frames_ - written_)
    throw InvalidInputError(path_ + ": more than the " + std::to_string(frames_) + " frames announced");
  if (!frames.allFinite()) throw InvalidInputError("write_gltf: non-finite position");
  for (Index k = 0; k < frames.cols() / 3; ++k) write_frame(frames.middleCols(3 * k, 3));
}

void GltfFrameWriter::write_frame(MatrixCRef frame) {
  if (written_ == 0) {
    base_ = frame;
    base_bounds_ = empty_bounds();
    for (Index i = 0; i < points_; ++i) {
      const float xyz[3] = {static_cast<float>(frame(i, 0)), static_cast<float>(frame(i, 1)),
                            static_cast<float>(frame(i, 2))};
      widen(base_bounds_, xyz);
    }
  }
  std::vector<float> values(static_cast<std::size_t>(3 * points_));
  std::array<float, 6> b = empty_bounds();
  for (Index i = 0; i < points_; ++i) {
    float* xyz = &values[static_cast<std::size_t>(3 * i)];
    for (int k = 0; k < 3; ++k) xyz[k] = static_cast<float>(frame(i, k) - base_(i, k));
    widen(b, xyz);
  }
  bounds_.push_back(b);
  targets_->stream().write(reinterpret_cast<const char*>(values.data()),
                           static_cast<std::streamsize>(values.size() * sizeof(float)));
  if (!targets_->stream()) throw IoError(path_ + ": cannot write its morph targets (disk full?)");
  ++written_;
}

std::string GltfFrameWriter::json(std::size_t buffer_bytes, bool glb) const {
  const std::size_t n = static_cast<std::size_t>(points_), T = static_cast<std::size_t>(frames_);
  nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array();
  std::size_t offset = 0;
  const auto view = [&](std::size_t bytes, int target) {
    nlohmann::json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}};
    if (target != 0) v["target"] = target;
    views.push_back(v);
    offset += bytes;  // every piece is a multiple of 4 bytes
    return views.size() - 1;
  };
  const auto vec3 = [&](const std::array<float, 6>& b) {
    accessors.push_back({{"bufferView", view(12 * n, kArrayBuffer)}, {"componentType", kFloat}, {"count", n},
                         {"type", "VEC3"}, {"min", bounds_json(b, 0)}, {"max", bounds_json(b, 3)}});
    return accessors.size() - 1;
  };
  nlohmann::json primitive = {{"attributes", {{"POSITION", vec3(base_bounds_)}}}};
  if (F_.rows() > 0) {
    const std::size_t count = 3 * static_cast<std::size_t>(F_.rows());
    accessors.push_back({{"bufferView", view(4 * count, kElementArray)}, {"componentType", kUnsignedInt},
                         {"count", count}, {"type", "SCALAR"}});
    primitive["indices"] = accessors.size() - 1;
    primitive["mode"] = 4;  // triangles
  } else {
    primitive["mode"] = 0;  // points
  }
  nlohmann::json targets = nlohmann::json::array();
  for (const auto& b : bounds_) targets.push_back({{"POSITION", vec3(b)}});
  primitive["targets"] = targets;
  const double first = key_time(start_frame_, fps_, 0), last = key_time(start_frame_, fps_, frames_ - 1);
  accessors.push_back({{"bufferView", view(4 * T, 0)}, {"componentType", kFloat}, {"count", T},
                       {"type", "SCALAR"}, {"min", {first}}, {"max", {last}}});
  const std::size_t input = accessors.size() - 1;
  accessors.push_back({{"bufferView", view(4 * T * T, 0)}, {"componentType", kFloat}, {"count", T * T},
                       {"type", "SCALAR"}});
  const std::size_t output = accessors.size() - 1;
  nlohmann::json buffer = {{"byteLength", buffer_bytes}};
  if (!glb) buffer["uri"] = "@BUFFER@";  // replaced by the data URI as it is written
  const std::string interpolation = options_.interpolation == GltfInterpolation::step ? "STEP" : "LINEAR";
  const nlohmann::json doc = {
      {"asset", {{"version", "2.0"}, {"generator", "cager"}}},
      {"buffers", {buffer}},
      {"bufferViews", views},
      {"accessors", accessors},
      {"meshes", {{{"name", "cager"}, {"primitives", {primitive}}, {"weights", std::vector<double>(T, 0.0)}}}},
      {"nodes", {{{"mesh", 0}, {"name", "cager"}}}},
      {"scenes", {{{"nodes", {0}}}}},
      {"scene", 0},
      {"animations",
       {{{"name", "cager"},
         {"samplers", {{{"input", input}, {"output", output}, {"interpolation", interpolation}}}},
         {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}}}}}}};
  return glb ? doc.dump() : doc.dump(2);
}

void GltfFrameWriter::commit() {
  if (written_ != frames_)
    throw InvalidInputError(path_ + ": " + std::to_string(written_) + " frames written, " + std::to_string(frames_) +
                            " announced");
  targets_->stream().flush();
  if (!targets_->stream()) throw IoError(path_ + ": cannot write its morph targets (disk full?)");
  const std::size_t n = static_cast<std::size_t>(points_), T = static_cast<std::size_t>(frames_);
  const std::size_t bytes = 12 * n + 12 * static_cast<std::size_t>(F_.rows()) + 12 * n * T + 4 * T + 4 * T * T;
  std::string text = json(bytes, glb_);
  AtomicOutputFile file(path_);
  std::ostream& out = file.stream();
  std::size_t tail = 0;
  if (glb_) {
    while (text.size() % 4 != 0) text.push_back(' ');
    const auto u32 = [&](std::uint32_t v) {
      const unsigned char b[4] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8),
                                  static_cast<unsigned char>(v >> 16), static_cast<unsigned char>(v >> 24)};
      out.write(reinterpret_cast<const char*>(b), 4);
    };
    const std::uint64_t total = 12 + 8 + text.size() + 8 + bytes;
    if (total > 0xffffffffu) throw InvalidInputError(path_ + ": over 4 GiB, more than a GLB can hold (write .gltf)");
    out.write("glTF", 4);
    u32(2);
    u32(static_cast<std::uint32_t>(total));
    u32(static_cast<std::uint32_t>(text.size()));
    out.write("JSON", 4);
    out << text;
    u32(static_cast<std::uint32_t>(bytes));
    out.write("BIN\0", 4);
  } else {
    tail = text.find("@BUFFER@");
    out << text.substr(0, tail) << "data:application/octet-stream;base64,";
  }
  BufferOut buffer(out, !glb_);
  std::vector<float> base(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < 3; ++k)
      base[3 * i + k] = static_cast<float>(base_(static_cast<Index>(i), static_cast<Index>(k)));
  buffer.put(base.data(), 4 * base.size());
  std::vector<std::uint32_t> indices(3 * static_cast<std::size_t>(F_.rows()));
  for (Index f = 0; f < F_.rows(); ++f)
    for (int c = 0; c < 3; ++c) indices[static_cast<std::size_t>(3 * f + c)] = static_cast<std::uint32_t>(F_(f, c));
  buffer.put(indices.data(), 4 * indices.size());
  copy_file_to(targets_->temporary_path(), buffer);
  for (Index t = 0; t < frames_; ++t) {
    const float time = key_time(start_frame_, fps_, t);
    buffer.put(&time, 4);
  }
  std::vector<float> row(T, 0.0f);  // the weights: row t selects target t
  for (std::size_t t = 0; t < T; ++t) {
    row[t] = 1.0f;
    buffer.put(row.data(), 4 * T);
    row[t] = 0.0f;
  }
  buffer.finish();
  if (!glb_) out << text.substr(tail + std::string("@BUFFER@").size());
  targets_.reset();  // the temporary targets go
  file.commit();
}

}  // namespace internal

void write_gltf(const std::string& path, const Sequence& sequence, IndexMatrixCRef F, const GltfWriteOptions& options) {
  const Eigen::MatrixXd& X = sequence.X;
  if (X.rows() == 0 || X.cols() == 0 || X.cols() % 3 != 0)
    throw InvalidInputError("write_gltf: the sequence must be n by 3T with n, T >= 1");
  if (!X.allFinite()) throw InvalidInputError("write_gltf: non-finite position");
  internal::GltfFrameWriter writer(path, X.rows(), X.cols() / 3, sequence.fps, sequence.start_frame, F, options);
  writer.write(X);
  writer.commit();
}

}  // namespace cager
