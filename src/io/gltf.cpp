#include <cager/io/gltf.hpp>

#include <cager/errors.hpp>

#include "internal/atomic_file.hpp"
#include "io/file_util.hpp"

// tinygltf is a shared library on Debian: its implementation is not compiled here.
#include <tiny_gltf.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <functional>
#include <vector>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>

namespace cager {
namespace {

using Matrix4 = Eigen::Matrix4d;

/// The largest key time accepted, in seconds (see read_gltf).
constexpr double kMaxKeyTime = 1e7;

/// A frame count for a message: an integer while it is one, else %g.
std::string count_text(double x) {
  if (x < 1e15) return std::to_string(static_cast<long long>(x));
  std::ostringstream s;
  s << x;
  return s.str();
}

// Images are irrelevant to geometry: accept them without decoding.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                void*) {
  return true;
}

class GltfBaker {
 public:
  GltfBaker(const tinygltf::Model& model, const std::string& name) : model_(model), name_(name) {}

  GltfAnimation bake(const GltfBakeOptions& options);

 private:
  [[noreturn]] void fail(const std::string& what) const { throw FormatError(name_, what); }

  int components(int type) const;
  double component(const unsigned char* p, int type, bool normalized) const;
  Eigen::MatrixXd accessor(int index, const std::string& what) const;
  std::vector<std::uint32_t> integers(int index, const std::string& what) const;

  void find_mesh_node();
  void compute_parents();
  Matrix4 global(int node, const std::vector<Matrix4>& local) const;

  struct Track {
    std::vector<double> times;
    Eigen::MatrixXd values;  // one row per output element
    enum class Mode { step, linear, cubic } mode = Mode::linear;
    int node = -1;
    std::string path;
  };
  std::vector<Track> tracks(int animation, Index targets) const;
  Eigen::VectorXd sample(const Track& track, double t) const;

  const tinygltf::Model& model_;
  const std::string& name_;
  int node_ = -1;  // node instancing the mesh, -1 when none does
  int mesh_ = -1;
  int primitive_ = -1;
  std::vector<int> parent_;
};

int GltfBaker::components(int type) const {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: fail("unsupported accessor type " + std::to_string(type));
  }
}

double GltfBaker::component(const unsigned char* p, int type, bool normalized) const {
  auto load = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return v;
  };
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const double v = load(std::int8_t{});
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const double v = load(std::uint8_t{});
      return normalized ? v / 255.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      const double v = load(std::int16_t{});
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const double v = load(std::uint16_t{});
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return load(std::uint32_t{});
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return load(float{});
    default: fail("unsupported component type " + std::to_string(type));
  }
}

/// An accessor as a count by components matrix, sparse substitution applied;
/// every offset is checked against its buffer view and buffer.
Eigen::MatrixXd GltfBaker::accessor(int index, const std::string& what) const {
  if (index < 0 || index >= static_cast<int>(model_.accessors.size()))
    fail(what + ": accessor " + std::to_string(index) + " does not exist");
  const tinygltf::Accessor& a = model_.accessors[static_cast<std::size_t>(index)];
  const int comps = components(a.type);
  const int size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
  if (size <= 0) fail(what + ": bad component type");
  const std::uint64_t element = static_cast<std::uint64_t>(comps) * static_cast<std::uint64_t>(size);

  auto view_bytes = [&](int view_index, std::uint64_t offset, std::uint64_t stride, std::uint64_t count,
                        std::uint64_t elem) -> const unsigned char* {
    if (view_index < 0 || view_index >= static_cast<int>(model_.bufferViews.size()))
      fail(what + ": buffer view " + std::to_string(view_index) + " does not exist");
    const tinygltf::BufferView& v = model_.bufferViews[static_cast<std::size_t>(view_index)];
    if (v.buffer < 0 || v.buffer >= static_cast<int>(model_.buffers.size()))
      fail(what + ": buffer " + std::to_string(v.buffer) + " does not exist");
    const auto& data = model_.buffers[static_cast<std::size_t>(v.buffer)].data;
    if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset)
      fail(what + ": buffer view runs past its buffer");
    if (count > 0) {
      const std::uint64_t last = stride * (count - 1);
      if (count - 1 > std::numeric_limits<std::uint64_t>::max() / std::max<std::uint64_t>(stride, 1) ||
          offset > v.byteLength || last > v.byteLength - offset || elem > v.byteLength - offset - last)
        fail(what + ": accessor runs past its buffer view");
    }
    return data.data() + v.byteOffset + offset;
  };

  if (a.count > (std::size_t{1} << 31)) fail(what + ": accessor count too large");
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(static_cast<Index>(a.count), comps);
  if (a.bufferView >= 0) {
    if (a.bufferView >= static_cast<int>(model_.bufferViews.size()))
      fail(what + ": buffer view " + std::to_string(a.bufferView) + " does not exist");
    const int stride = a.ByteStride(model_.bufferViews[static_cast<std::size_t>(a.bufferView)]);
    if (stride <= 0 || static_cast<std::uint64_t>(stride) < element) fail(what + ": bad byte stride");
    const unsigned char* p = view_bytes(a.bufferView, a.byteOffset, static_cast<std::uint64_t>(stride), a.count, element);
    for (Index i = 0; i < out.rows(); ++i)
      for (int c = 0; c < comps; ++c)
        out(i, c) = component(p + static_cast<std::size_t>(i) * static_cast<std::size_t>(stride) +
                                  static_cast<std::size_t>(c * size),
                              a.componentType, a.normalized);
  }
  if (a.sparse.isSparse) {
    const auto count = static_cast<std::uint64_t>(std::max(a.sparse.count, 0));
    const int index_type = a.sparse.indices.componentType;
    const int index_size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(index_type));
    if (index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      fail(what + ": bad sparse index type");
    const unsigned char* ip = view_bytes(a.sparse.indices.bufferView, static_cast<std::uint64_t>(std::max(a.sparse.indices.byteOffset, 0)),
                                         static_cast<std::uint64_t>(index_size), count, static_cast<std::uint64_t>(index_size));
    const unsigned char* vp = view_bytes(a.sparse.values.bufferView, static_cast<std::uint64_t>(std::max(a.sparse.values.byteOffset, 0)),
                                         element, count, element);
    for (std::uint64_t s = 0; s < count; ++s) {
      const double target = component(ip + s * static_cast<std::uint64_t>(index_size), index_type, false);
      if (target < 0 || target >= static_cast<double>(out.rows())) fail(what + ": sparse index out of range");
      for (int c = 0; c < comps; ++c)
        out(static_cast<Index>(target), c) =
            component(vp + s * element + static_cast<std::uint64_t>(c * size), a.componentType, a.normalized);
    }
  }
  if (!out.allFinite()) fail(what + ": non-finite value");
  return out;
}

std::vector<std::uint32_t> GltfBaker::integers(int index, const std::string& what) const {
  const Eigen::MatrixXd values = accessor(index, what);
  std::vector<std::uint32_t> out(static_cast<std::size_t>(values.size()));
  for (Index i = 0; i < values.rows(); ++i)
    for (Index c = 0; c < values.cols(); ++c) {
      const double v = values(i, c);
      if (v < 0 || v > std::numeric_limits<std::uint32_t>::max() || v != std::floor(v))
        fail(what + ": not an unsigned integer");
      out[static_cast<std::size_t>(i * values.cols() + c)] = static_cast<std::uint32_t>(v);
    }
  return out;
}

void GltfBaker::compute_parents() {
  parent_.assign(model_.nodes.size(), -1);
  for (std::size_t n = 0; n < model_.nodes.size(); ++n)
    for (int child : model_.nodes[n].children) {
      if (child < 0 || child >= static_cast<int>(model_.nodes.size())) fail("node child out of range");
      if (parent_[static_cast<std::size_t>(child)] >= 0 || child == static_cast<int>(n))
        fail("node " + std::to_string(child) + " has two parents");
      parent_[static_cast<std::size_t>(child)] = static_cast<int>(n);
    }
  // a cycle would make global() loop: walk every chain once
  for (std::size_t n = 0; n < model_.nodes.size(); ++n) {
    std::size_t steps = 0;
    for (int p = parent_[n]; p >= 0; p = parent_[static_cast<std::size_t>(p)])
      if (++steps > model_.nodes.size()) fail("the node hierarchy has a cycle");
  }
}

bool has_positions(const tinygltf::Mesh& mesh, int& primitive) {
  for (std::size_t p = 0; p < mesh.primitives.size(); ++p)
    if (mesh.primitives[p].attributes.count("POSITION")) {
      primitive = static_cast<int>(p);
      return true;
    }
  return false;
}

void GltfBaker::find_mesh_node() {
  std::vector<int> roots;
  const int scene = model_.defaultScene >= 0 ? model_.defaultScene : 0;
  if (scene < static_cast<int>(model_.scenes.size()))
    roots = model_.scenes[static_cast<std::size_t>(scene)].nodes;
  else
    for (std::size_t n = 0; n < parent_.size(); ++n)
      if (parent_[n] < 0) roots.push_back(static_cast<int>(n));
  std::vector<int> stack(roots.rbegin(), roots.rend());
  std::size_t visits = 0;
  while (!stack.empty() && visits++ <= model_.nodes.size()) {
    const int n = stack.back();
    stack.pop_back();
    if (n < 0 || n >= static_cast<int>(model_.nodes.size())) fail("scene node out of range");
    const tinygltf::Node& node = model_.nodes[static_cast<std::size_t>(n)];
    if (node.mesh >= static_cast<int>(model_.meshes.size())) fail("node mesh out of range");
    if (node.mesh >= 0 && has_positions(model_.meshes[static_cast<std::size_t>(node.mesh)], primitive_)) {
      node_ = n;
      mesh_ = node.mesh;
      return;
    }
    stack.insert(stack.end(), node.children.rbegin(), node.children.rend());
  }
  for (std::size_t m = 0; m < model_.meshes.size(); ++m)
    if (has_positions(model_.meshes[m], primitive_)) {
      mesh_ = static_cast<int>(m);
      return;
    }
  fail("no mesh primitive with a POSITION attribute");
}

Matrix4 local_matrix(const tinygltf::Node& node, const Eigen::Vector3d& t, const Eigen::Quaterniond& r,
                     const Eigen::Vector3d& s, bool animated) {
  if (node.matrix.size() == 16 && !animated) {
    Matrix4 M;
    for (int i = 0; i < 16; ++i) M(i % 4, i / 4) = node.matrix[static_cast<std::size_t>(i)];  // column-major
    return M;
  }
  Matrix4 M = Matrix4::Identity();
  M.topLeftCorner<3, 3>() = r.normalized().toRotationMatrix() * s.asDiagonal();
  M.topRightCorner<3, 1>() = t;
  return M;
}

Matrix4 GltfBaker::global(int node, const std::vector<Matrix4>& local) const {
  Matrix4 M = local[static_cast<std::size_t>(node)];
  for (int p = parent_[static_cast<std::size_t>(node)]; p >= 0; p = parent_[static_cast<std::size_t>(p)])
    M = local[static_cast<std::size_t>(p)] * M;
  return M;
}

std::vector<GltfBaker::Track> GltfBaker::tracks(int animation, Index targets) const {
  std::vector<Track> out;
  if (model_.animations.empty()) return out;
  if (animation < 0 || animation >= static_cast<int>(model_.animations.size()))
    throw InvalidInputError(name_ + ": animation " + std::to_string(animation) + " does not exist (the file has " +
                            std::to_string(model_.animations.size()) + ")");
  const tinygltf::Animation& anim = model_.animations[static_cast<std::size_t>(animation)];
  for (const tinygltf::AnimationChannel& channel : anim.channels) {
    const std::string what = "animation " + std::to_string(animation) + " channel " + channel.target_path;
    if (channel.target_node < 0 || channel.target_node >= static_cast<int>(model_.nodes.size()))
      continue;  // no target node: the channel animates nothing
    if (channel.sampler < 0 || channel.sampler >= static_cast<int>(anim.samplers.size()))
      fail(what + ": sampler out of range");
    const tinygltf::AnimationSampler& sampler = anim.samplers[static_cast<std::size_t>(channel.sampler)];
    Track track;
    track.node = channel.target_node;
    track.path = channel.target_path;
    if (sampler.interpolation == "STEP")
      track.mode = Track::Mode::step;
    else if (sampler.interpolation == "CUBICSPLINE")
      track.mode = Track::Mode::cubic;
    else if (sampler.interpolation.empty() || sampler.interpolation == "LINEAR")
      track.mode = Track::Mode::linear;
    else
      fail(what + ": unknown interpolation " + sampler.interpolation);
    const Eigen::MatrixXd times = accessor(sampler.input, what + " input");
    if (times.cols() != 1 || times.rows() == 0) fail(what + ": input must be non-empty scalars");
    track.times.assign(times.data(), times.data() + times.rows());
    // Bounded so that durations and frame counts stay exact in double and in
    // Index (3e38 s would overflow the frame count's conversion).
    for (std::size_t k = 0; k < track.times.size(); ++k)
      if (!(std::abs(track.times[k]) <= kMaxKeyTime))
        fail(what + ": key time " + std::to_string(track.times[k]) + " at key " + std::to_string(k) +
             " is not finite or beyond 1e7 s");
    for (std::size_t k = 1; k < track.times.size(); ++k)
      if (!(track.times[k] > track.times[k - 1])) fail(what + ": key times must increase");
    const Eigen::MatrixXd values = accessor(sampler.output, what + " output");
    const Index keys = static_cast<Index>(track.times.size()) * (track.mode == Track::Mode::cubic ? 3 : 1);
    Index width = 0;
    if (track.path == "translation" || track.path == "scale")
      width = 3;
    else if (track.path == "rotation")
      width = 4;
    else if (track.path == "weights")
      width = targets;
    else
      continue;  // e.g. "pointer" extensions: not geometry
    if (track.path == "weights") {
      if (values.cols() != 1 || values.rows() != keys * width) fail(what + ": output has the wrong size");
      if (width == 0) continue;
      Eigen::MatrixXd reshaped(keys, width);
      for (Index k = 0; k < keys; ++k) reshaped.row(k) = values.col(0).segment(k * width, width).transpose();
      track.values = reshaped;
    } else {
      if (values.cols() != width || values.rows() != keys) fail(what + ": output has the wrong size");
      track.values = values;
    }
    out.push_back(std::move(track));
  }
  return out;
}

Eigen::VectorXd GltfBaker::sample(const Track& track, double t) const {
  const auto& times = track.times;
  const Index keys = static_cast<Index>(times.size());
  const bool cubic = track.mode == Track::Mode::cubic;
  auto value = [&](Index k) -> Eigen::VectorXd { return track.values.row(cubic ? 3 * k + 1 : k).transpose(); };
  // key times are float32 in files: a sample within round-off of a key is that key
  const double eps = 1e-6 * std::max(1.0, std::abs(t));
  const auto after = std::upper_bound(times.begin(), times.end(), t + eps);
  if (after == times.begin()) return value(0);
  const Index k = static_cast<Index>(after - times.begin()) - 1;
  if (k == keys - 1 || std::abs(t - times[static_cast<std::size_t>(k)]) <= eps || track.mode == Track::Mode::step)
    return value(k);
  const double t0 = times[static_cast<std::size_t>(k)], t1 = times[static_cast<std::size_t>(k) + 1];
  const double dt = t1 - t0;
  const double s = std::clamp((t - t0) / dt, 0.0, 1.0);
  Eigen::VectorXd a = value(k), b = value(k + 1);
  if (cubic) {
    const Eigen::VectorXd out_tangent = track.values.row(3 * k + 2).transpose();
    const Eigen::VectorXd in_tangent = track.values.row(3 * (k + 1)).transpose();
    const double s2 = s * s, s3 = s2 * s;
    Eigen::VectorXd v = (2 * s3 - 3 * s2 + 1) * a + (s3 - 2 * s2 + s) * dt * out_tangent +
                        (-2 * s3 + 3 * s2) * b + (s3 - s2) * dt * in_tangent;
    if (track.path == "rotation") v.normalize();
    return v;
  }
  if (track.path == "rotation") {
    const Eigen::Quaterniond qa(a(3), a(0), a(1), a(2)), qb(b(3), b(0), b(1), b(2));
    const Eigen::Quaterniond q = qa.normalized().slerp(s, qb.normalized());
    return Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
  }
  return (1 - s) * a + s * b;
}

GltfAnimation GltfBaker::bake(const GltfBakeOptions& options) {
  if (!(options.fps > 0) || !std::isfinite(options.fps)) throw InvalidInputError("glTF bake: fps must be positive");
  if (options.frames < 0) throw InvalidInputError("glTF bake: frames must be >= 0");
  compute_parents();
  find_mesh_node();
  const tinygltf::Mesh& mesh = model_.meshes[static_cast<std::size_t>(mesh_)];
  const tinygltf::Primitive& prim = mesh.primitives[static_cast<std::size_t>(primitive_)];

  const Eigen::MatrixXd base = accessor(prim.attributes.at("POSITION"), "POSITION");
  if (base.cols() != 3) fail("POSITION must be VEC3");
  const Index n = base.rows();

  // faces, in stored order
  std::vector<std::uint32_t> idx;
  if (prim.indices >= 0) {
    idx = integers(prim.indices, "indices");
  } else {
    idx.resize(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) idx[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(i);
  }
  for (std::uint32_t i : idx)
    if (i >= static_cast<std::uint64_t>(n)) fail("index " + std::to_string(i) + " out of range");
  std::vector<std::array<std::uint32_t, 3>> tris;
  const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (idx.size() % 3 != 0) fail("triangle list with " + std::to_string(idx.size()) + " indices");
    for (std::size_t i = 0; i + 2 < idx.size(); i += 3) tris.push_back({idx[i], idx[i + 1], idx[i + 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (std::size_t i = 0; i + 2 < idx.size(); ++i)
      tris.push_back({idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    for (std::size_t i = 1; i + 1 < idx.size(); ++i) tris.push_back({idx[i], idx[i + 1], idx[0]});
  }
  GltfAnimation out;
  out.mesh.F.resize(static_cast<Index>(tris.size()), 3);
  for (std::size_t t = 0; t < tris.size(); ++t)
    for (int c = 0; c < 3; ++c) out.mesh.F(static_cast<Index>(t), c) = static_cast<int>(tris[t][static_cast<std::size_t>(c)]);

  // morph targets
  std::vector<Eigen::MatrixXd> targets;
  for (std::size_t k = 0; k < prim.targets.size(); ++k) {
    const auto it = prim.targets[k].find("POSITION");
    Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, 3);
    if (it != prim.targets[k].end()) {
      d = accessor(it->second, "morph target " + std::to_string(k) + " POSITION");
      if (d.rows() != n || d.cols() != 3) fail("morph target " + std::to_string(k) + " has the wrong size");
    }
    targets.push_back(std::move(d));
  }
  const auto target_count = static_cast<Index>(targets.size());
  out.morph_targets = target_count;
  Eigen::VectorXd default_weights = Eigen::VectorXd::Zero(target_count);
  const std::vector<double>& stored =
      node_ >= 0 && !model_.nodes[static_cast<std::size_t>(node_)].weights.empty()
          ? model_.nodes[static_cast<std::size_t>(node_)].weights
          : mesh.weights;
  for (Index k = 0; k < std::min<Index>(target_count, static_cast<Index>(stored.size())); ++k)
    default_weights(k) = stored[static_cast<std::size_t>(k)];

  // skin
  const tinygltf::Skin* skin = nullptr;
  std::vector<Matrix4> inverse_bind;
  std::vector<std::pair<std::vector<std::uint32_t>, Eigen::MatrixXd>> influences;  // joints, weights per set
  if (node_ >= 0 && model_.nodes[static_cast<std::size_t>(node_)].skin >= 0) {
    const int s = model_.nodes[static_cast<std::size_t>(node_)].skin;
    if (s >= static_cast<int>(model_.skins.size())) fail("skin out of range");
    skin = &model_.skins[static_cast<std::size_t>(s)];
    for (int j : skin->joints)
      if (j < 0 || j >= static_cast<int>(model_.nodes.size())) fail("skin joint out of range");
    const std::size_t joints = skin->joints.size();
    inverse_bind.assign(joints, Matrix4::Identity());
    if (skin->inverseBindMatrices >= 0) {
      const Eigen::MatrixXd ibm = accessor(skin->inverseBindMatrices, "inverseBindMatrices");
      if (ibm.cols() != 16 || ibm.rows() < static_cast<Index>(joints)) fail("inverseBindMatrices has the wrong size");
      for (std::size_t j = 0; j < joints; ++j)
        for (int i = 0; i < 16; ++i) inverse_bind[j](i % 4, i / 4) = ibm(static_cast<Index>(j), i);
    }
    for (int set = 0;; ++set) {
      const auto ji = prim.attributes.find("JOINTS_" + std::to_string(set));
      const auto wi = prim.attributes.find("WEIGHTS_" + std::to_string(set));
      if (ji == prim.attributes.end() || wi == prim.attributes.end()) break;
      std::vector<std::uint32_t> j = integers(ji->second, "JOINTS_" + std::to_string(set));
      Eigen::MatrixXd w = accessor(wi->second, "WEIGHTS_" + std::to_string(set));
      if (j.size() != static_cast<std::size_t>(4 * n) || w.rows() != n || w.cols() != 4)
        fail("JOINTS/WEIGHTS_" + std::to_string(set) + " must be VEC4 per vertex");
      for (std::uint32_t v : j)
        if (v >= joints) fail("joint index " + std::to_string(v) + " out of range");
      influences.emplace_back(std::move(j), std::move(w));
    }
    if (influences.empty()) fail("skinned mesh without JOINTS_0/WEIGHTS_0");
    out.skinned = true;
  }

  // time grid
  const std::vector<Track> all = tracks(options.animation, target_count);
  double first = 0, last = 0;
  if (!all.empty()) {
    first = std::numeric_limits<double>::infinity();
    last = -first;
    for (const Track& tr : all) {
      first = std::min(first, tr.times.front());
      last = std::max(last, tr.times.back());
    }
    out.animation_name = model_.animations[static_cast<std::size_t>(options.animation)].name;
  }
  // The count is bounded in double before it becomes an Index, then the
  // positions' bytes: both before anything per frame is allocated.
  const double wanted = options.frames > 0 ? static_cast<double>(options.frames)
                                           : std::floor((last - first) * options.fps + 1e-6) + 1;
  const std::string span = "animation of " + std::to_string(last - first) + " s at " +
                           std::to_string(options.fps) + " fps";
  if (!(wanted <= static_cast<double>(options.max_frames)))
    fail(span + " bakes " + count_text(wanted) + " frames, more than the maximum of " +
         std::to_string(options.max_frames) + " (GltfBakeOptions::max_frames)");
  const Index frames = static_cast<Index>(wanted);
  std::uint64_t bake_bytes = 0;
  if (!internal::checked_size(static_cast<std::uint64_t>(n) * 24u, static_cast<std::uint64_t>(frames), 0,
                              bake_bytes) ||
      bake_bytes > options.max_bake_bytes)
    fail(span + ": " + std::to_string(frames) + " frames of " + std::to_string(n) +
         " points need more than the bake budget of " + std::to_string(options.max_bake_bytes) +
         " bytes (GltfBakeOptions::max_bake_bytes)");

  std::vector<Eigen::Vector3d> rest_t(model_.nodes.size(), Eigen::Vector3d::Zero());
  std::vector<Eigen::Quaterniond> rest_r(model_.nodes.size(), Eigen::Quaterniond::Identity());
  std::vector<Eigen::Vector3d> rest_s(model_.nodes.size(), Eigen::Vector3d::Ones());
  for (std::size_t i = 0; i < model_.nodes.size(); ++i) {
    const tinygltf::Node& nd = model_.nodes[i];
    if (nd.translation.size() == 3) rest_t[i] = Eigen::Vector3d(nd.translation[0], nd.translation[1], nd.translation[2]);
    if (nd.rotation.size() == 4) rest_r[i] = Eigen::Quaterniond(nd.rotation[3], nd.rotation[0], nd.rotation[1], nd.rotation[2]);
    if (nd.scale.size() == 3) rest_s[i] = Eigen::Vector3d(nd.scale[0], nd.scale[1], nd.scale[2]);
  }
  std::vector<char> animated(model_.nodes.size(), 0);
  for (const Track& tr : all)
    if (tr.path != "weights") animated[static_cast<std::size_t>(tr.node)] = 1;

  out.sequence.X.resize(n, 3 * frames);
  out.sequence.fps = options.fps;
  out.sequence.start_frame = first * options.fps;
  std::vector<Matrix4> local(model_.nodes.size());
  for (Index f = 0; f < frames; ++f) {
    const double t = first + static_cast<double>(f) / options.fps;
    auto T = rest_t;
    auto R = rest_r;
    auto S = rest_s;
    Eigen::VectorXd weights = default_weights;
    for (const Track& tr : all) {
      const Eigen::VectorXd v = sample(tr, t);
      const auto node = static_cast<std::size_t>(tr.node);
      if (tr.path == "translation") T[node] = v;
      else if (tr.path == "scale") S[node] = v;
      else if (tr.path == "rotation") R[node] = Eigen::Quaterniond(v(3), v(0), v(1), v(2));
      else if (tr.path == "weights" && tr.node == node_) weights = v;
    }
    for (std::size_t i = 0; i < model_.nodes.size(); ++i)
      local[i] = local_matrix(model_.nodes[i], T[i], R[i], S[i], animated[i] != 0);

    Eigen::MatrixXd P = base;
    for (Index k = 0; k < target_count; ++k)
      if (weights(k) != 0) P += weights(k) * targets[static_cast<std::size_t>(k)];

    auto frame = out.sequence.frame(f);
    if (skin) {
      std::vector<Matrix4> joint(skin->joints.size());
      for (std::size_t j = 0; j < joint.size(); ++j) joint[j] = global(skin->joints[j], local) * inverse_bind[j];
      for (Index i = 0; i < n; ++i) {
        Matrix4 M = Matrix4::Zero();
        for (const auto& [js, ws] : influences)
          for (int c = 0; c < 4; ++c)
            if (ws(i, c) != 0) M += ws(i, c) * joint[js[static_cast<std::size_t>(4 * i + c)]];
        frame.row(i) = (M.topLeftCorner<3, 3>() * P.row(i).transpose() + M.topRightCorner<3, 1>()).transpose();
      }
    } else {
      const Matrix4 M = node_ >= 0 ? global(node_, local) : Matrix4::Identity();
      frame = ((P * M.topLeftCorner<3, 3>().transpose()).rowwise() + M.topRightCorner<3, 1>().transpose());
    }
  }
  if (!out.sequence.X.allFinite()) fail("baked positions are not finite");
  out.mesh.V = out.sequence.frame(0);
  return out;
}

// External buffers (and images, skipped anyway) are read through these
// instead of tinygltf's stream reader: a uri naming /dev/zero or a pipe must
// not be read without end. From memory, nothing outside is read at all.
bool read_external_file(std::vector<unsigned char>* out, std::string* err, const std::string& path, void*) {
  try {
    const std::string bytes = internal::read_whole_file(path);
    out->assign(bytes.begin(), bytes.end());
    return true;
  } catch (const Error& e) {
    if (err) *err += e.what();
    return false;
  }
}
bool refuse_external_file(std::vector<unsigned char>*, std::string* err, const std::string& path, void*) {
  if (err) *err += "external file '" + path + "' is not resolved when parsing from memory";
  return false;
}
// (tinygltf's own test opens the file, and opening a FIFO waits for a writer)
bool file_exists(const std::string& path, void*) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}
std::string keep_path(const std::string& path, void*) { return path; }

GltfAnimation load(const std::string& name, const GltfBakeOptions& options, bool external_files,
                   const std::function<bool(tinygltf::TinyGLTF&, tinygltf::Model&, std::string&, std::string&)>& parse) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  loader.SetFsCallbacks({&file_exists, &keep_path,
                         external_files ? &read_external_file : &refuse_external_file, &tinygltf::WriteWholeFile,
                         nullptr});
  tinygltf::Model model;
  std::string err, warn;
  if (!parse(loader, model, err, warn)) throw FormatError(name, "glTF: " + (err.empty() ? warn : err));
  return GltfBaker(model, name).bake(options);
}

bool is_glb(std::string_view bytes) { return bytes.size() >= 4 && bytes.substr(0, 4) == "glTF"; }

// ---------------------------------------------------------------------------
// Writing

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

GltfAnimation read_gltf(const std::string& path, const GltfBakeOptions& options) {
  const std::string bytes = internal::read_whole_file(path);
  if (bytes.size() > std::numeric_limits<unsigned int>::max()) throw FormatError(path, "file too large");
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  return load(path, options, true, [&](tinygltf::TinyGLTF& loader, tinygltf::Model& model, std::string& err, std::string& warn) {
    if (is_glb(bytes))
      return loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                         static_cast<unsigned int>(bytes.size()), base_dir);
    return loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()),
                                      base_dir);
  });
}

GltfAnimation parse_gltf(std::string_view bytes, const std::string& name, const GltfBakeOptions& options) {
  if (bytes.size() > std::numeric_limits<unsigned int>::max()) throw FormatError(name, "file too large");
  return load(name, options, false, [&](tinygltf::TinyGLTF& loader, tinygltf::Model& model, std::string& err, std::string& warn) {
    if (is_glb(bytes))
      return loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                         static_cast<unsigned int>(bytes.size()), "");
    return loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()), "");
  });
}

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
