// Writing a sequence as a morph-target glTF animation: one target per frame,
// one key per frame whose weights select that frame's target.

#include <cager/io/gltf.hpp>

#include <cager/errors.hpp>

#include "internal/atomic_file.hpp"

// tinygltf is a shared library on Debian: its implementation is not compiled here.
#include <tiny_gltf.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <vector>

namespace cager {
namespace {

/// Appends `bytes` to the buffer as a new buffer view (4-byte aligned); returns its index.
int add_view(tinygltf::Model& model, const void* bytes, std::size_t size, int target) {
  auto& data = model.buffers[0].data;
  while (data.size() % 4 != 0) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = size;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(bytes);
  data.insert(data.end(), p, p + size);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

int add_accessor(tinygltf::Model& model, int view, int component, int type, std::size_t count,
                 std::vector<double> lo = {}, std::vector<double> hi = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = component;
  a.type = type;
  a.count = count;
  a.minValues = std::move(lo);
  a.maxValues = std::move(hi);
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size()) - 1;
}

int add_vec3(tinygltf::Model& model, const Eigen::MatrixXd& P, int target) {
  std::vector<float> values(static_cast<std::size_t>(P.size()));
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -std::numeric_limits<double>::infinity());
  for (Index i = 0; i < P.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      const float v = static_cast<float>(P(i, k));
      values[static_cast<std::size_t>(3 * i + k)] = v;
      lo[static_cast<std::size_t>(k)] = std::min(lo[static_cast<std::size_t>(k)], static_cast<double>(v));
      hi[static_cast<std::size_t>(k)] = std::max(hi[static_cast<std::size_t>(k)], static_cast<double>(v));
    }
  const int view = add_view(model, values.data(), values.size() * sizeof(float), target);
  return add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                      static_cast<std::size_t>(P.rows()), lo, hi);
}

}  // namespace

void write_gltf(const std::string& path, const Sequence& sequence, IndexMatrixCRef F, const GltfWriteOptions& options) {
  const Eigen::MatrixXd& X = sequence.X;
  if (X.rows() == 0 || X.cols() == 0 || X.cols() % 3 != 0)
    throw InvalidInputError("write_gltf: the sequence must be n by 3T with n, T >= 1");
  if (!X.allFinite()) throw InvalidInputError("write_gltf: non-finite position");
  if (F.size() > 0 && (F.cols() != 3 || F.minCoeff() < 0 || F.maxCoeff() >= X.rows()))
    throw InvalidInputError("write_gltf: faces must be #F by 3 indices into the points");
  if (!(sequence.fps > 0) || !std::isfinite(sequence.fps) || !std::isfinite(sequence.start_frame))
    throw InvalidInputError("write_gltf: fps must be positive and start frame finite");
  const Index T = X.cols() / 3;

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "cager";
  model.buffers.resize(1);

  tinygltf::Primitive prim;
  const Eigen::MatrixXd base = sequence.frame(0);
  prim.attributes["POSITION"] = add_vec3(model, base, TINYGLTF_TARGET_ARRAY_BUFFER);
  if (F.rows() > 0) {
    std::vector<std::uint32_t> indices(static_cast<std::size_t>(3 * F.rows()));
    for (Index t = 0; t < F.rows(); ++t)
      for (int c = 0; c < 3; ++c) indices[static_cast<std::size_t>(3 * t + c)] = static_cast<std::uint32_t>(F(t, c));
    const int view = add_view(model, indices.data(), indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    prim.indices = add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, indices.size());
    prim.mode = TINYGLTF_MODE_TRIANGLES;
  } else {
    prim.mode = TINYGLTF_MODE_POINTS;
  }
  for (Index t = 0; t < T; ++t) {
    const Eigen::MatrixXd displacement = sequence.frame(t) - base;
    prim.targets.push_back({{"POSITION", add_vec3(model, displacement, TINYGLTF_TARGET_ARRAY_BUFFER)}});
  }
  tinygltf::Mesh mesh;
  mesh.name = "cager";
  mesh.primitives.push_back(prim);
  mesh.weights.assign(static_cast<std::size_t>(T), 0.0);
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "cager";
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  // one key per frame; its weights select that frame's target
  std::vector<float> times(static_cast<std::size_t>(T));
  for (Index t = 0; t < T; ++t)
    times[static_cast<std::size_t>(t)] = static_cast<float>((sequence.start_frame + static_cast<double>(t)) / sequence.fps);
  for (std::size_t t = 1; t < times.size(); ++t)
    if (!(times[t] > times[t - 1])) throw InvalidInputError("write_gltf: frame times are not distinct in float32");
  std::vector<float> weights(static_cast<std::size_t>(T * T), 0.0f);
  for (Index t = 0; t < T; ++t) weights[static_cast<std::size_t>(t * T + t)] = 1.0f;
  const int input = add_accessor(model, add_view(model, times.data(), times.size() * 4, 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                                 TINYGLTF_TYPE_SCALAR, times.size(), {times.front()}, {times.back()});
  const int output = add_accessor(model, add_view(model, weights.data(), weights.size() * 4, 0),
                                  TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, weights.size());
  tinygltf::Animation anim;
  anim.name = "cager";
  tinygltf::AnimationSampler sampler;
  sampler.input = input;
  sampler.output = output;
  sampler.interpolation = options.interpolation == GltfInterpolation::step ? "STEP" : "LINEAR";
  anim.samplers.push_back(sampler);
  tinygltf::AnimationChannel channel;
  channel.sampler = 0;
  channel.target_node = 0;
  channel.target_path = "weights";
  anim.channels.push_back(channel);
  model.animations.push_back(anim);

  bool binary = options.container == GltfWriteOptions::Container::glb;
  if (options.container == GltfWriteOptions::Container::from_extension) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    binary = ext == ".glb";
  }
  tinygltf::TinyGLTF writer;
  std::ostringstream stream;
  if (!writer.WriteGltfSceneToStream(&model, stream, !binary, binary))
    throw IoError("cannot serialise glTF for " + path);
  internal::write_file_atomic(path, stream.str());
}


}  // namespace cager
