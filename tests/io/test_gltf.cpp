#include <cager/errors.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/sequence_io.hpp>

#include "io/io_test_util.hpp"
#include "support/shapes.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>

namespace cager {
namespace {

using nlohmann::json;

// An independent, minimal glTF writer for the tests (it shares no code with
// the library's writer): one buffer, tightly packed float/uint views.
class GltfBuilder {
 public:
  GltfBuilder() {
    doc_["asset"] = {{"version", "2.0"}};
    doc_["buffers"] = json::array();
    doc_["bufferViews"] = json::array();
    doc_["accessors"] = json::array();
  }
  json& doc() { return doc_; }

  int floats(const std::vector<float>& v, const std::string& type, bool bounds = false, int comps = 1) {
    const int view = add_view(v.data(), v.size() * 4);
    json a = {{"bufferView", view}, {"componentType", 5126}, {"count", v.size() / static_cast<std::size_t>(comps)},
              {"type", type}};
    if (bounds) {
      std::vector<float> lo(static_cast<std::size_t>(comps), 1e30f), hi(static_cast<std::size_t>(comps), -1e30f);
      for (std::size_t i = 0; i < v.size(); ++i) {
        lo[i % static_cast<std::size_t>(comps)] = std::min(lo[i % static_cast<std::size_t>(comps)], v[i]);
        hi[i % static_cast<std::size_t>(comps)] = std::max(hi[i % static_cast<std::size_t>(comps)], v[i]);
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    doc_["accessors"].push_back(a);
    return static_cast<int>(doc_["accessors"].size()) - 1;
  }
  int vec3(const Eigen::MatrixXd& P) {
    std::vector<float> v;
    for (Index i = 0; i < P.rows(); ++i)
      for (int k = 0; k < 3; ++k) v.push_back(static_cast<float>(P(i, k)));
    return floats(v, "VEC3", true, 3);
  }
  int indices(const Eigen::MatrixXi& F) {
    std::vector<std::uint32_t> v;
    for (Index t = 0; t < F.rows(); ++t)
      for (int c = 0; c < 3; ++c) v.push_back(static_cast<std::uint32_t>(F(t, c)));
    const int view = add_view(v.data(), v.size() * 4);
    doc_["accessors"].push_back({{"bufferView", view}, {"componentType", 5125}, {"count", v.size()}, {"type", "SCALAR"}});
    return static_cast<int>(doc_["accessors"].size()) - 1;
  }
  int joints(const std::vector<std::uint16_t>& v) {
    const int view = add_view(v.data(), v.size() * 2);
    doc_["accessors"].push_back({{"bufferView", view}, {"componentType", 5123}, {"count", v.size() / 4}, {"type", "VEC4"}});
    return static_cast<int>(doc_["accessors"].size()) - 1;
  }

  /// The .gltf text, its buffer as a base64 data URI.
  std::string gltf() {
    json d = doc_;
    d["buffers"] = json::array({{{"byteLength", data_.size()},
                                 {"uri", "data:application/octet-stream;base64," + base64(data_)}}});
    return d.dump();
  }

 private:
  int add_view(const void* p, std::size_t size) {
    while (data_.size() % 4) data_.push_back(0);
    doc_["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", data_.size()}, {"byteLength", size}});
    const auto* b = static_cast<const unsigned char*>(p);
    data_.insert(data_.end(), b, b + size);
    return static_cast<int>(doc_["bufferViews"].size()) - 1;
  }
  static std::string base64(const std::vector<unsigned char>& in) {
    static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t i = 0; i < in.size(); i += 3) {
      const std::uint32_t n = (std::uint32_t{in[i]} << 16) | (i + 1 < in.size() ? std::uint32_t{in[i + 1]} << 8 : 0) |
                              (i + 2 < in.size() ? std::uint32_t{in[i + 2]} : 0);
      out += kAlphabet[(n >> 18) & 63];
      out += kAlphabet[(n >> 12) & 63];
      out += i + 1 < in.size() ? kAlphabet[(n >> 6) & 63] : '=';
      out += i + 2 < in.size() ? kAlphabet[n & 63] : '=';
    }
    return out;
  }
  json doc_;
  std::vector<unsigned char> data_;
};

Eigen::MatrixXd as_float(const Eigen::MatrixXd& X) { return X.cast<float>().cast<double>(); }

/// Piecewise-linear or step interpolation of keyed rows, as the glTF spec defines them.
Eigen::VectorXd keyed(const std::vector<double>& times, const Eigen::MatrixXd& values, double t, bool step) {
  if (t <= times.front()) return values.row(0).transpose();
  if (t >= times.back()) return values.row(values.rows() - 1).transpose();
  std::size_t k = 0;
  while (times[k + 1] <= t) ++k;
  if (step) return values.row(static_cast<Index>(k)).transpose();
  const double s = (t - times[k]) / (times[k + 1] - times[k]);
  return ((1 - s) * values.row(static_cast<Index>(k)) + s * values.row(static_cast<Index>(k) + 1)).transpose();
}

TEST(Gltf, MorphTargetAnimationBakesToTheAnalyticPositions) {
  const Mesh sphere = test::icosphere(1);
  const Eigen::MatrixXd base = as_float(sphere.V);
  Eigen::MatrixXd d0 = Eigen::MatrixXd::Zero(base.rows(), 3);
  d0.col(0) = 0.5 * base.col(0);
  d0 = as_float(d0);
  const Eigen::MatrixXd d1 = as_float(0.3 * test::random_points(base.rows(), -1, 1, 9));
  const std::vector<double> times = {0.0, 1.0, 2.0};
  Eigen::MatrixXd w(3, 2);
  w << 0, 0, 1, 0.5, 0.25, 1;
  const Eigen::Vector3d offset(1, 2, 3);

  for (bool step : {false, true}) {
    GltfBuilder b;
    const int pos = b.vec3(base);
    const int t0 = b.vec3(d0);
    const int t1 = b.vec3(d1);
    const int idx = b.indices(sphere.F);
    const int in = b.floats({0.f, 1.f, 2.f}, "SCALAR", true);
    const int out = b.floats({0.f, 0.f, 1.f, 0.5f, 0.25f, 1.f}, "SCALAR");
    b.doc()["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}, {"indices", idx},
                                            {"targets", {{{"POSITION", t0}}, {{"POSITION", t1}}}}}}},
                          {"weights", {0.0, 0.0}}}};
    b.doc()["nodes"] = {{{"mesh", 0}, {"translation", {offset.x(), offset.y(), offset.z()}}}};
    b.doc()["scenes"] = {{{"nodes", {0}}}};
    b.doc()["scene"] = 0;
    b.doc()["animations"] = {{{"samplers", {{{"input", in}, {"output", out}, {"interpolation", step ? "STEP" : "LINEAR"}}}},
                              {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}}}}};
    test::ScratchDir dir;
    const std::string path = dir.file("morph.gltf");
    std::ofstream(path) << b.gltf();

    const GltfAnimation baked = read_gltf(path, {.fps = 4.0});
    ASSERT_EQ(baked.sequence.frames(), 9);
    EXPECT_EQ(baked.morph_targets, 2);
    EXPECT_FALSE(baked.skinned);
    EXPECT_EQ(baked.mesh.F, sphere.F);
    for (Index f = 0; f < 9; ++f) {
      const Eigen::VectorXd wt = keyed(times, w, f / 4.0, step);
      Eigen::MatrixXd expected = base + wt(0) * d0 + wt(1) * d1;
      expected.rowwise() += offset.transpose();
      EXPECT_LT((baked.sequence.frame(f) - expected).cwiseAbs().maxCoeff(), 1e-6) << "frame " << f << " step " << step;
    }
  }
}

Eigen::Matrix4d translation(double x, double y, double z) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topRightCorner<3, 1>() << x, y, z;
  return M;
}
Eigen::Matrix4d rotation_z(double angle) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return M;
}

TEST(Gltf, SkinnedAnimationBakesToTheAnalyticPositions) {
  // a bar from y = 0 to y = 2 bending at a joint at y = 1, its root sliding along x
  Mesh bar = test::box(0.2, 1.0, 0.2, 1, 6, 1);
  bar.V.col(1).array() += 1.0;
  const Eigen::MatrixXd V = as_float(bar.V);
  std::vector<std::uint16_t> joints;
  std::vector<float> weights;
  Eigen::VectorXd w1(V.rows());
  for (Index i = 0; i < V.rows(); ++i) {
    const float a = static_cast<float>(std::clamp(V(i, 1) / 2.0, 0.0, 1.0));
    w1(i) = a;
    joints.insert(joints.end(), {0, 1, 0, 0});
    weights.insert(weights.end(), {1.0f - a, a, 0.0f, 0.0f});
  }
  const double quarter = std::numbers::pi / 4;  // 90 degrees at t = 1 -> half-angle pi/4
  GltfBuilder b;
  const int pos = b.vec3(V);
  const int idx = b.indices(bar.F);
  const int jnt = b.joints(joints);
  const int wgt = b.floats(weights, "VEC4", false, 4);
  std::vector<float> ibm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,    // joint 0 at the origin
                            1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1};  // joint 1 at y = 1 (column-major)
  const int inv = b.floats(ibm, "MAT4", false, 16);
  const int times = b.floats({0.f, 1.f}, "SCALAR", true);
  const int slide = b.floats({0, 0, 0, 1, 0, 0}, "VEC3", false, 3);
  const int bend = b.floats({0, 0, 0, 1, 0, 0, static_cast<float>(std::sin(quarter)), static_cast<float>(std::cos(quarter))},
                            "VEC4", false, 4);
  b.doc()["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}, {"JOINTS_0", jnt}, {"WEIGHTS_0", wgt}}},
                                         {"indices", idx}}}}}};
  // the skinned mesh's own node transform is ignored (glTF 2.0, 3.7.3)
  b.doc()["nodes"] = {{{"mesh", 0}, {"skin", 0}, {"translation", {5, 5, 5}}},
                      {{"children", {2}}},
                      {{"translation", {0, 1, 0}}}};
  b.doc()["skins"] = {{{"joints", {1, 2}}, {"inverseBindMatrices", inv}}};
  b.doc()["scenes"] = {{{"nodes", {0, 1}}}};
  b.doc()["animations"] = {{{"samplers", {{{"input", times}, {"output", slide}}, {{"input", times}, {"output", bend}}}},
                            {"channels", {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}},
                                          {{"sampler", 1}, {"target", {{"node", 2}, {"path", "rotation"}}}}}}}};
  test::ScratchDir dir;
  const std::string path = dir.file("skin.gltf");
  std::ofstream(path) << b.gltf();

  const GltfAnimation baked = read_gltf(path, {.fps = 8.0});
  ASSERT_EQ(baked.sequence.frames(), 9);
  EXPECT_TRUE(baked.skinned);
  for (Index f = 0; f < 9; ++f) {
    const double t = f / 8.0;
    const Eigen::Matrix4d G0 = translation(t, 0, 0);
    const Eigen::Matrix4d G1 = G0 * translation(0, 1, 0) * rotation_z(2 * quarter * t);  // slerp: uniform angle
    const Eigen::Matrix4d B0 = G0, B1 = G1 * translation(0, -1, 0);
    double worst = 0;
    for (Index i = 0; i < V.rows(); ++i) {
      const Eigen::Vector4d p(V(i, 0), V(i, 1), V(i, 2), 1.0);
      const Eigen::Vector4d q = (1 - w1(i)) * (B0 * p) + w1(i) * (B1 * p);
      worst = std::max(worst, (baked.sequence.frame(f).row(i).transpose() - q.head<3>()).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-6) << "frame " << f;
  }
  // the bar's tip turned 90 degrees about the joint: it points along -x at t = 1
  const Index tip = [&] {
    Index best = 0;
    for (Index i = 0; i < V.rows(); ++i)
      if (V(i, 1) > V(best, 1)) best = i;
    return best;
  }();
  const double y0 = V(tip, 1), x0 = V(tip, 0);
  ASSERT_NEAR(w1(tip), 1.0, 1e-12);
  EXPECT_NEAR(baked.sequence.frame(8)(tip, 0), 1.0 - (y0 - 1.0), 1e-6);
  EXPECT_NEAR(baked.sequence.frame(8)(tip, 1), 1.0 + x0, 1e-6);
}

TEST(Gltf, CubicSplineTranslationFollowsTheHermiteCurve) {
  const Mesh tet = test::tetrahedron();
  GltfBuilder b;
  const int pos = b.vec3(as_float(tet.V));
  const int times = b.floats({0.f, 2.f}, "SCALAR", true);
  // in-tangent, value, out-tangent per key
  const int out = b.floats({0, 0, 0, 0, 0, 0, 3, 0, 0, /**/ 0, 0, 0, 2, 0, 0, 0, 0, 0}, "VEC3", false, 3);
  b.doc()["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}, {"mode", 0}}}}}};
  b.doc()["nodes"] = {{{"mesh", 0}}};
  b.doc()["animations"] = {{{"samplers", {{{"input", times}, {"output", out}, {"interpolation", "CUBICSPLINE"}}}},
                            {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}}}};
  const GltfAnimation baked = parse_gltf(b.gltf(), "cubic.gltf", {.fps = 2.0});
  ASSERT_EQ(baked.sequence.frames(), 5);
  EXPECT_EQ(baked.mesh.F.rows(), 0);  // points
  for (Index f = 0; f < 5; ++f) {
    const double s = f / 4.0, dt = 2.0;
    const double x = (s * s * s - 2 * s * s + s) * dt * 3 + (-2 * s * s * s + 3 * s * s) * 2;
    EXPECT_NEAR(baked.sequence.frame(f)(0, 0) - as_float(tet.V)(0, 0), x, 1e-6) << f;
  }
}

/// A tetrahedron translated linearly along x between two key times.
std::string translated_tetrahedron(float t0, float t1, bool bounds = true) {
  GltfBuilder b;
  const int pos = b.vec3(as_float(test::tetrahedron().V));
  const int times = b.floats({t0, t1}, "SCALAR", bounds);
  const int out = b.floats({0, 0, 0, 1, 0, 0}, "VEC3", false, 3);
  b.doc()["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}, {"mode", 0}}}}}};
  b.doc()["nodes"] = {{{"mesh", 0}}};
  b.doc()["animations"] = {{{"samplers", {{{"input", times}, {"output", out}}}},
                            {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}}}};
  return b.gltf();
}

/// Expects parse_gltf to throw a FormatError naming the file whose message has `fragment`.
void expect_bake_refused(const std::string& bytes, const GltfBakeOptions& options, const std::string& fragment) {
  try {
    parse_gltf(bytes, "long.gltf", options);
    ADD_FAILURE() << "accepted; expected an error with '" << fragment << "'";
  } catch (const FormatError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("long.gltf"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(Gltf, LongAnimationsAreRefusedBeforeBaking) {
  // a few hundred bytes announcing 1e5 s: 2.4 million frames at 24 fps
  const std::string bytes = translated_tetrahedron(0.f, 1e5f);
  expect_bake_refused(bytes, {.fps = 24.0}, "2400001 frames, more than the maximum of 1000000");
  expect_bake_refused(bytes, {.fps = 24.0, .frames = 2'000'000}, "GltfBakeOptions::max_frames");
  // the byte budget: 4 points by 3 by 8 bytes is 96 bytes a frame
  expect_bake_refused(bytes, {.fps = 24.0, .frames = 11, .max_bake_bytes = 1000}, "bake budget of 1000 bytes");
  EXPECT_EQ(parse_gltf(bytes, "long.gltf", {.fps = 24.0, .frames = 10, .max_bake_bytes = 1000}).sequence.frames(),
            10);
  // within the bounds the same file bakes
  EXPECT_EQ(parse_gltf(translated_tetrahedron(0.f, 1.f), "short.gltf", {.fps = 24.0}).sequence.frames(), 25);
}

TEST(Gltf, NonFiniteOrHugeKeyTimesAreRejected) {
  // 3e38 s once overflowed the frame count's conversion to an integer
  expect_bake_refused(translated_tetrahedron(0.f, 3e38f), {.fps = 24.0}, "key time");
  expect_bake_refused(translated_tetrahedron(-3e38f, 0.f), {.fps = 24.0, .frames = 4}, "at key 0");
  expect_bake_refused(translated_tetrahedron(0.f, 2e7f), {.fps = 24.0, .frames = 4}, "is not finite or beyond 1e7 s");
  // (the accessor reader refuses non-finite values first)
  expect_bake_refused(translated_tetrahedron(0.f, std::numeric_limits<float>::infinity(), false), {.fps = 24.0},
                      "input: non-finite value");
  expect_bake_refused(translated_tetrahedron(std::numeric_limits<float>::quiet_NaN(), 1.f, false), {.fps = 24.0},
                      "input: non-finite value");
}

TEST(Gltf, ExternalBuffersAreReadOnlyFromRegularFiles) {
  test::ScratchDir dir;
  ASSERT_EQ(::mkfifo(dir.file("pipe.bin").c_str(), 0600), 0);
  const std::string positions(36, '\0');  // three points at the origin
  test::write_bytes(dir.file("points.bin"), positions);
  auto gltf_with_buffer = [](const std::string& uri) {
    json d = {{"asset", {{"version", "2.0"}}},
              {"buffers", {{{"byteLength", 36}, {"uri", uri}}}},
              {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}}}},
              {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"},
                              {"min", {0, 0, 0}}, {"max", {0, 0, 0}}}}},
              {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"mode", 0}}}}}}},
              {"nodes", {{{"mesh", 0}}}}};
    return d.dump();
  };
  test::write_bytes(dir.file("ok.gltf"), gltf_with_buffer("points.bin"));
  EXPECT_EQ(read_gltf(dir.file("ok.gltf")).mesh.V.rows(), 3);
  // a FIFO (opening it with a stream waits for a writer) and a device
  std::filesystem::create_symlink("/dev/zero", dir.path() / "zero.bin");
  for (const std::string uri : {"pipe.bin", "zero.bin"}) {
    test::write_bytes(dir.file("bad.gltf"), gltf_with_buffer(uri));
    try {
      read_gltf(dir.file("bad.gltf"));
      ADD_FAILURE() << "accepted a buffer from " << uri;
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << uri << ": " << e.what();
    }
  }
  // from memory nothing outside is read
  EXPECT_THROW(parse_gltf(gltf_with_buffer(dir.file("points.bin")), "mem.gltf"), FormatError);
}

Sequence wobbling_sphere(Index frames) {
  const Mesh sphere = test::icosphere(2);
  Sequence seq;
  seq.X.resize(sphere.V.rows(), 3 * frames);
  for (Index t = 0; t < frames; ++t) {
    Eigen::MatrixXd P = sphere.V;
    P.col(0) *= 1.0 + 0.2 * std::sin(0.4 * t);
    P.col(2).array() += 0.1 * t;
    seq.frame(t) = P;
  }
  seq.fps = 25.0;
  seq.start_frame = 10.0;
  return seq;
}

TEST(Gltf, WrittenMorphAnimationsReadBackAsTheSameSequence) {
  const Sequence seq = wobbling_sphere(12);
  const Eigen::MatrixXi F = test::icosphere(2).F;
  test::ScratchDir dir;
  for (const std::string name : {"a.gltf", "a.glb"})
    for (GltfInterpolation interpolation : {GltfInterpolation::step, GltfInterpolation::linear}) {
      const std::string path = dir.file(name);
      write_gltf(path, seq, F, {.interpolation = interpolation});
      std::ifstream file(path, std::ios::binary);
      std::string head(4, '\0');
      file.read(head.data(), 4);
      EXPECT_EQ(head == "glTF", name == "a.glb");
      const GltfAnimation back = read_gltf(path, {.fps = seq.fps});
      ASSERT_EQ(back.sequence.frames(), seq.frames()) << name;
      EXPECT_EQ(back.mesh.F, F);
      EXPECT_EQ(back.morph_targets, seq.frames());
      EXPECT_NEAR(back.sequence.start_frame, seq.start_frame, 1e-4);
      // float32 storage: relative round-off only
      EXPECT_LT((back.sequence.X - seq.X).cwiseAbs().maxCoeff(), 1e-6 * (1 + seq.X.cwiseAbs().maxCoeff())) << name;
    }
}

TEST(Gltf, LinearWeightsBlendNeighbouringFramesAndStepHoldsThem) {
  const Sequence seq = wobbling_sphere(5);
  test::ScratchDir dir;
  const std::string linear = dir.file("linear.glb"), step = dir.file("step.glb");
  write_gltf(linear, seq, test::icosphere(2).F, {.interpolation = GltfInterpolation::linear});
  write_gltf(step, seq, test::icosphere(2).F, {.interpolation = GltfInterpolation::step});
  const GltfAnimation fine = read_gltf(linear, {.fps = 2 * seq.fps});
  const GltfAnimation held = read_gltf(step, {.fps = 2 * seq.fps});
  ASSERT_EQ(fine.sequence.frames(), 9);
  for (Index t = 0; t + 1 < 5; ++t) {
    const Eigen::MatrixXd mid = 0.5 * (seq.frame(t) + seq.frame(t + 1));
    EXPECT_LT((fine.sequence.frame(2 * t + 1) - mid).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LT((held.sequence.frame(2 * t + 1) - seq.frame(t)).cwiseAbs().maxCoeff(), 1e-5);
  }
}

TEST(Gltf, PointCloudsAreWrittenAsPoints) {
  Sequence seq = wobbling_sphere(3);
  const std::string bytes = [&] {
    test::ScratchDir dir;
    write_gltf(dir.file("p.gltf"), seq, Eigen::MatrixXi(0, 3));
    return test::read_bytes(dir.file("p.gltf"));
  }();
  const GltfAnimation back = parse_gltf(bytes, "p.gltf", {.fps = seq.fps});
  EXPECT_EQ(back.mesh.F.rows(), 0);
  EXPECT_EQ(back.sequence.points(), seq.points());
}

TEST(Gltf, SequenceIoDispatchesGltfBothWaysWithFacesRateAndStartFrame) {
  const Sequence seq = wobbling_sphere(9);
  const Eigen::MatrixXi F = test::icosphere(2).F;
  test::ScratchDir dir;
  for (const std::string name : {"s.gltf", "s.GLB"}) {
    const std::string path = dir.file(name);
    EXPECT_TRUE(is_gltf_path(path));
    write_sequence(path, seq, F);
    // Baked at the rate it was written at: one frame per key, the same start frame.
    const Sequence back = read_sequence(path, {.gltf_fps = seq.fps});
    ASSERT_EQ(back.frames(), seq.frames()) << name;
    EXPECT_DOUBLE_EQ(back.fps, seq.fps);
    EXPECT_NEAR(back.start_frame, seq.start_frame, 1e-4);
    EXPECT_LT((back.X - seq.X).cwiseAbs().maxCoeff(), 1e-6 * (1 + seq.X.cwiseAbs().maxCoeff())) << name;
    EXPECT_EQ(read_gltf(path, {.fps = seq.fps}).mesh.F, F);
    // Baked at twice the rate: a frame between every two keys, the first and last keys kept.
    const Sequence twice = read_sequence(path, {.gltf_fps = 2 * seq.fps});
    EXPECT_EQ(twice.frames(), 2 * seq.frames() - 1);
    EXPECT_LT((twice.frame(2 * (seq.frames() - 1)) - seq.frame(seq.frames() - 1)).cwiseAbs().maxCoeff(), 1e-5);
  }
  EXPECT_FALSE(is_gltf_path(dir.file("s.pc2")));
  EXPECT_FALSE(is_gltf_path(dir.file("frames.gltf.d/frame_*.obj")));
  EXPECT_THROW(read_sequence(dir.file("s.gltf"), {.gltf_fps = 0.0}), InvalidInputError);
}

TEST(Gltf, MalformedFilesAreFormatErrorsNamingTheFile) {
  test::ScratchDir dir;
  EXPECT_THROW(read_gltf(dir.file("missing.gltf")), IoError);
  EXPECT_THROW(parse_gltf("not json", "bad.gltf"), FormatError);
  EXPECT_THROW(parse_gltf("glTF\x02\0\0\0", "bad.glb"), FormatError);
  // an accessor reaching past its buffer view
  GltfBuilder b;
  const int pos = b.vec3(test::tetrahedron().V);
  b.doc()["accessors"][static_cast<std::size_t>(pos)]["count"] = 100;
  b.doc()["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}}};
  try {
    parse_gltf(b.gltf(), "short.gltf");
    ADD_FAILURE() << "accepted an accessor past its buffer";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("short.gltf"), std::string::npos);
  }
  // no mesh at all
  GltfBuilder empty;
  empty.doc()["nodes"] = {{{"name", "x"}}};
  EXPECT_THROW(parse_gltf(empty.gltf(), "empty.gltf"), FormatError);
}

TEST(Gltf, WriteRejectsBadInput) {
  test::ScratchDir dir;
  Sequence seq = wobbling_sphere(2);
  Eigen::MatrixXi F = test::icosphere(2).F;
  F(0, 0) = static_cast<int>(seq.points());
  EXPECT_THROW(write_gltf(dir.file("x.gltf"), seq, F), InvalidInputError);
  seq.X(0, 0) = std::nan("");
  EXPECT_THROW(write_gltf(dir.file("x.gltf"), seq, test::icosphere(2).F), InvalidInputError);
}

}  // namespace
}  // namespace cager
