#include <cager/io/gltf.hpp>

#include <cager/errors.hpp>

#include "internal/atomic_file.hpp"
#include "io/file_util.hpp"
#include "io/stream_internal.hpp"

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
#include <memory>
#include <sstream>
#include <type_traits>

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

  struct Prepared;
  /// Everything but the frames: the checks, the mesh, the tracks, the time grid.
  std::unique_ptr<Prepared> prepare(const GltfBakeOptions& options, GltfAnimation& out);
  /// Frames [first, first + count) of the grid into X (n by 3 count).
  void bake_range(const Prepared& in, Index first, Index count, Eigen::Ref<Eigen::MatrixXd> X) const;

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

  // The stages of bake().
  struct Morphs {
    std::vector<Eigen::MatrixXd> targets;  // n by 3 displacements
    Eigen::VectorXd default_weights;
  };
  struct Skinning {
    const tinygltf::Skin* skin = nullptr;
    std::vector<Matrix4> inverse_bind;
    std::vector<std::pair<std::vector<std::uint32_t>, Eigen::MatrixXd>> influences;  // joints, weights per set
  };
  struct Pose {
    std::vector<Eigen::Vector3d> T;
    std::vector<Eigen::Quaterniond> R;
    std::vector<Eigen::Vector3d> S;
  };
  // What every frame is baked from.
  struct Frame {
    Eigen::MatrixXd base;  // n by 3 POSITION
    Morphs morphs;
    Skinning skinning;
    std::vector<Track> tracks;
    Pose rest;
    std::vector<char> animated;  // per node: a track moves it
  };
  Eigen::MatrixXi faces(const tinygltf::Primitive& prim, Index n) const;
  Morphs morphs(const tinygltf::Mesh& mesh, const tinygltf::Primitive& prim, Index n) const;
  Skinning skinning(const tinygltf::Primitive& prim, Index n) const;
  Index frame_count(const GltfBakeOptions& options, double first, double last, Index n) const;
  Pose rest_pose() const;
  void bake_frame(double t, const Frame& in, std::vector<Matrix4>& local, Eigen::Ref<Eigen::MatrixXd> frame) const;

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

/// An integer component; normalised, c / max of its type (clamped at -1 for
/// the signed types, whose lowest value is one below -max).
template <typename T>
double integer_component(const unsigned char* p, bool normalized) {
  T raw;
  std::memcpy(&raw, p, sizeof raw);
  const double v = raw;
  if (!normalized) return v;
  const double scaled = v / static_cast<double>(std::numeric_limits<T>::max());
  return std::is_signed_v<T> ? std::max(scaled, -1.0) : scaled;
}

double GltfBaker::component(const unsigned char* p, int type, bool normalized) const {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return integer_component<std::int8_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return integer_component<std::uint8_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_SHORT: return integer_component<std::int16_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return integer_component<std::uint16_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return integer_component<std::uint32_t>(p, false);
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, sizeof v);
      return v;
    }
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

/// The primitive's triangles, in stored order (strips and fans triangulated).
Eigen::MatrixXi GltfBaker::faces(const tinygltf::Primitive& prim, Index n) const {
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
  Eigen::MatrixXi F(static_cast<Index>(tris.size()), 3);
  for (std::size_t t = 0; t < tris.size(); ++t)
    for (int c = 0; c < 3; ++c) F(static_cast<Index>(t), c) = static_cast<int>(tris[t][static_cast<std::size_t>(c)]);
  return F;
}

/// The morph targets' POSITION displacements (n by 3 each, zero when a target has none)
/// and the default weights of the mesh's node, or of the mesh.
GltfBaker::Morphs GltfBaker::morphs(const tinygltf::Mesh& mesh, const tinygltf::Primitive& prim, Index n) const {
  Morphs out;
  for (std::size_t k = 0; k < prim.targets.size(); ++k) {
    const auto it = prim.targets[k].find("POSITION");
    Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, 3);
    if (it != prim.targets[k].end()) {
      d = accessor(it->second, "morph target " + std::to_string(k) + " POSITION");
      if (d.rows() != n || d.cols() != 3) fail("morph target " + std::to_string(k) + " has the wrong size");
    }
    out.targets.push_back(std::move(d));
  }
  const auto target_count = static_cast<Index>(out.targets.size());
  out.default_weights = Eigen::VectorXd::Zero(target_count);
  const std::vector<double>& stored =
      node_ >= 0 && !model_.nodes[static_cast<std::size_t>(node_)].weights.empty()
          ? model_.nodes[static_cast<std::size_t>(node_)].weights
          : mesh.weights;
  for (Index k = 0; k < std::min<Index>(target_count, static_cast<Index>(stored.size())); ++k)
    out.default_weights(k) = stored[static_cast<std::size_t>(k)];
  return out;
}

/// The skin of the mesh's node, its inverse bind matrices and every
/// JOINTS_k/WEIGHTS_k set; no skin when the node has none.
GltfBaker::Skinning GltfBaker::skinning(const tinygltf::Primitive& prim, Index n) const {
  Skinning out;
  if (node_ < 0 || model_.nodes[static_cast<std::size_t>(node_)].skin < 0) return out;
  const int s = model_.nodes[static_cast<std::size_t>(node_)].skin;
  if (s >= static_cast<int>(model_.skins.size())) fail("skin out of range");
  out.skin = &model_.skins[static_cast<std::size_t>(s)];
  for (int j : out.skin->joints)
    if (j < 0 || j >= static_cast<int>(model_.nodes.size())) fail("skin joint out of range");
  const std::size_t joints = out.skin->joints.size();
  out.inverse_bind.assign(joints, Matrix4::Identity());
  if (out.skin->inverseBindMatrices >= 0) {
    const Eigen::MatrixXd ibm = accessor(out.skin->inverseBindMatrices, "inverseBindMatrices");
    if (ibm.cols() != 16 || ibm.rows() < static_cast<Index>(joints)) fail("inverseBindMatrices has the wrong size");
    for (std::size_t j = 0; j < joints; ++j)
      for (int i = 0; i < 16; ++i) out.inverse_bind[j](i % 4, i / 4) = ibm(static_cast<Index>(j), i);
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
    out.influences.emplace_back(std::move(j), std::move(w));
  }
  if (out.influences.empty()) fail("skinned mesh without JOINTS_0/WEIGHTS_0");
  return out;
}

/// The frames to bake from `first` to `last` seconds: bounded in double
/// before it becomes an Index, then the positions' bytes, both before
/// anything per frame is allocated.
Index GltfBaker::frame_count(const GltfBakeOptions& options, double first, double last, Index n) const {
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
  return frames;
}

/// Every node's rest translation, rotation and scale.
GltfBaker::Pose GltfBaker::rest_pose() const {
  Pose rest{std::vector<Eigen::Vector3d>(model_.nodes.size(), Eigen::Vector3d::Zero()),
            std::vector<Eigen::Quaterniond>(model_.nodes.size(), Eigen::Quaterniond::Identity()),
            std::vector<Eigen::Vector3d>(model_.nodes.size(), Eigen::Vector3d::Ones())};
  for (std::size_t i = 0; i < model_.nodes.size(); ++i) {
    const tinygltf::Node& nd = model_.nodes[i];
    if (nd.translation.size() == 3) rest.T[i] = Eigen::Vector3d(nd.translation[0], nd.translation[1], nd.translation[2]);
    if (nd.rotation.size() == 4) rest.R[i] = Eigen::Quaterniond(nd.rotation[3], nd.rotation[0], nd.rotation[1], nd.rotation[2]);
    if (nd.scale.size() == 3) rest.S[i] = Eigen::Vector3d(nd.scale[0], nd.scale[1], nd.scale[2]);
  }
  return rest;
}

/// The mesh's points at time t, world space, into frame.
void GltfBaker::bake_frame(double t, const Frame& in, std::vector<Matrix4>& local,
                           Eigen::Ref<Eigen::MatrixXd> frame) const {
  Pose pose = in.rest;
  Eigen::VectorXd weights = in.morphs.default_weights;
  for (const Track& tr : in.tracks) {
    const Eigen::VectorXd v = sample(tr, t);
    const auto node = static_cast<std::size_t>(tr.node);
    if (tr.path == "translation") pose.T[node] = v;
    else if (tr.path == "scale") pose.S[node] = v;
    else if (tr.path == "rotation") pose.R[node] = Eigen::Quaterniond(v(3), v(0), v(1), v(2));
    else if (tr.path == "weights" && tr.node == node_) weights = v;
  }
  for (std::size_t i = 0; i < model_.nodes.size(); ++i)
    local[i] = local_matrix(model_.nodes[i], pose.T[i], pose.R[i], pose.S[i], in.animated[i] != 0);

  Eigen::MatrixXd P = in.base;
  for (Index k = 0; k < static_cast<Index>(in.morphs.targets.size()); ++k)
    if (weights(k) != 0) P += weights(k) * in.morphs.targets[static_cast<std::size_t>(k)];

  if (in.skinning.skin) {
    const Skinning& skin = in.skinning;
    std::vector<Matrix4> joint(skin.skin->joints.size());
    for (std::size_t j = 0; j < joint.size(); ++j) joint[j] = global(skin.skin->joints[j], local) * skin.inverse_bind[j];
    for (Index i = 0; i < P.rows(); ++i) {
      Matrix4 M = Matrix4::Zero();
      for (const auto& [js, ws] : skin.influences)
        for (int c = 0; c < 4; ++c)
          if (ws(i, c) != 0) M += ws(i, c) * joint[js[static_cast<std::size_t>(4 * i + c)]];
      frame.row(i) = (M.topLeftCorner<3, 3>() * P.row(i).transpose() + M.topRightCorner<3, 1>()).transpose();
    }
  } else {
    const Matrix4 M = node_ >= 0 ? global(node_, local) : Matrix4::Identity();
    frame = ((P * M.topLeftCorner<3, 3>().transpose()).rowwise() + M.topRightCorner<3, 1>().transpose());
  }
}

struct GltfBaker::Prepared {
  Frame in;
  Index frames = 0;
  double first = 0;  // time of frame 0
  double fps = 24;
};

std::unique_ptr<GltfBaker::Prepared> GltfBaker::prepare(const GltfBakeOptions& options, GltfAnimation& out) {
  if (!(options.fps > 0) || !std::isfinite(options.fps)) throw InvalidInputError("glTF bake: fps must be positive");
  if (options.frames < 0) throw InvalidInputError("glTF bake: frames must be >= 0");
  compute_parents();
  find_mesh_node();
  const tinygltf::Mesh& mesh = model_.meshes[static_cast<std::size_t>(mesh_)];
  const tinygltf::Primitive& prim = mesh.primitives[static_cast<std::size_t>(primitive_)];

  Frame in;
  in.base = accessor(prim.attributes.at("POSITION"), "POSITION");
  if (in.base.cols() != 3) fail("POSITION must be VEC3");
  const Index n = in.base.rows();
  out.mesh.F = faces(prim, n);
  in.morphs = morphs(mesh, prim, n);
  const auto target_count = static_cast<Index>(in.morphs.targets.size());
  out.morph_targets = target_count;
  in.skinning = skinning(prim, n);
  out.skinned = in.skinning.skin != nullptr;

  // The time grid: from the earliest key of any track to the latest.
  in.tracks = tracks(options.animation, target_count);
  double first = 0, last = 0;
  if (!in.tracks.empty()) {
    first = std::numeric_limits<double>::infinity();
    last = -first;
    for (const Track& tr : in.tracks) {
      first = std::min(first, tr.times.front());
      last = std::max(last, tr.times.back());
    }
    out.animation_name = model_.animations[static_cast<std::size_t>(options.animation)].name;
  }
  const Index frames = frame_count(options, first, last, n);

  in.rest = rest_pose();
  in.animated.assign(model_.nodes.size(), 0);
  for (const Track& tr : in.tracks)
    if (tr.path != "weights") in.animated[static_cast<std::size_t>(tr.node)] = 1;

  out.sequence.fps = options.fps;
  out.sequence.start_frame = first * options.fps;
  auto prepared = std::make_unique<Prepared>();
  prepared->in = std::move(in);
  prepared->frames = frames;
  prepared->first = first;
  prepared->fps = options.fps;
  return prepared;
}

void GltfBaker::bake_range(const Prepared& in, Index first, Index count, Eigen::Ref<Eigen::MatrixXd> X) const {
  std::vector<Matrix4> local(model_.nodes.size());
  for (Index f = 0; f < count; ++f)
    bake_frame(in.first + static_cast<double>(first + f) / in.fps, in.in, local, X.middleCols(3 * f, 3));
  if (!X.allFinite()) fail("baked positions are not finite");
}

GltfAnimation GltfBaker::bake(const GltfBakeOptions& options) {
  GltfAnimation out;
  const std::unique_ptr<Prepared> in = prepare(options, out);
  out.sequence.X.resize(in->in.base.rows(), 3 * in->frames);
  bake_range(*in, 0, in->frames, out.sequence.X);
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

using ParseFn = std::function<bool(tinygltf::TinyGLTF&, tinygltf::Model&, std::string&, std::string&)>;

void parse_model(const std::string& name, bool external_files, const ParseFn& parse, tinygltf::Model& model) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  loader.SetFsCallbacks({&file_exists, &keep_path,
                         external_files ? &read_external_file : &refuse_external_file, &tinygltf::WriteWholeFile,
                         nullptr});
  std::string err, warn;
  if (!parse(loader, model, err, warn)) throw FormatError(name, "glTF: " + (err.empty() ? warn : err));
}

GltfAnimation load(const std::string& name, const GltfBakeOptions& options, bool external_files, const ParseFn& parse) {
  tinygltf::Model model;
  parse_model(name, external_files, parse, model);
  return GltfBaker(model, name).bake(options);
}

bool is_glb(std::string_view bytes) { return bytes.size() >= 4 && bytes.substr(0, 4) == "glTF"; }

/// Parses the file at `path` (external buffers resolved next to it).
void parse_file(const std::string& path, tinygltf::Model& model) {
  const std::string bytes = internal::read_whole_file(path);
  if (bytes.size() > std::numeric_limits<unsigned int>::max()) throw FormatError(path, "file too large");
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  parse_model(path, true, [&](tinygltf::TinyGLTF& loader, tinygltf::Model& m, std::string& err, std::string& warn) {
    if (is_glb(bytes))
      return loader.LoadBinaryFromMemory(&m, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                         static_cast<unsigned int>(bytes.size()), base_dir);
    return loader.LoadASCIIFromString(&m, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()),
                                      base_dir);
  }, model);
}

/// The parsed model and the baker's preparation, kept for the frames asked later.
class StreamBaker final : public internal::GltfFrameBaker {
 public:
  StreamBaker(const std::string& path, const GltfBakeOptions& options) : name_(path) {
    parse_file(path, model_);
    prepared_ = baker_.prepare(options, animation_);
  }
  Index points() const override { return prepared_->in.base.rows(); }
  Index frames() const override { return prepared_->frames; }
  double fps() const override { return animation_.sequence.fps; }
  double start_frame() const override { return animation_.sequence.start_frame; }
  void bake(Index first, Index count, Eigen::MatrixXd& out) const override {
    out.resize(points(), 3 * count);
    baker_.bake_range(*prepared_, first, count, out);
  }

 private:
  std::string name_;
  tinygltf::Model model_;
  GltfBaker baker_{model_, name_};
  GltfAnimation animation_;  // timing and faces only: no frame
  std::unique_ptr<GltfBaker::Prepared> prepared_;
};

}  // namespace

GltfAnimation read_gltf(const std::string& path, const GltfBakeOptions& options) {
  tinygltf::Model model;
  parse_file(path, model);
  return GltfBaker(model, path).bake(options);
}

std::unique_ptr<internal::GltfFrameBaker> internal::open_gltf_baker(const std::string& path, double fps,
                                                                    int animation) {
  return std::make_unique<StreamBaker>(path, GltfBakeOptions{.fps = fps, .animation = animation});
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

}  // namespace cager
