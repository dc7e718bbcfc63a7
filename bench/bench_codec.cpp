// Google Benchmark kernels of the .cager codec: packing and unpacking
// throughput (bytes of raw float32 frames per second) and the time to decode
// one frame's points from its cage (a #P by m times m by 3 product).
//
// On real data (../shared/data/samba) the cage trajectories are a stand-in:
// each cage vertex follows the mean motion of its 20 nearest mesh points, so
// the sizes show what the codec does with motion captured at that scale,
// not what a fitted cage sequence costs.

#include <cager/codec/cager_file.hpp>
#include <cager/codec/decoder.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/mesh.hpp>

#include <benchmark/benchmark.h>
#include <omp.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace {

std::string samba_dir() {
  const std::filesystem::path p = std::filesystem::path(CAGER_SHARED_DATA_DIR) / "samba";
  return std::filesystem::exists(p / "animation.pc2") ? p.string() : std::string();
}

/// Synthetic stand-in of samba's sizes: a noisy sphere and a cage that sways.
cager::CagerArchive synthetic_archive(cager::Index n, cager::Index m, cager::Index frames) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  cager::CagerArchive a;
  a.reference_points.resize(n, 3);
  for (cager::Index i = 0; i < n; ++i) {
    Eigen::Vector3d p(g(rng), g(rng), g(rng));
    a.reference_points.row(i) = p.normalized().cast<float>().cast<double>();
  }
  a.reference_faces.resize(2 * n - 4, 3);
  for (cager::Index t = 0; t < a.reference_faces.rows(); ++t)
    for (int c = 0; c < 3; ++c) a.reference_faces(t, c) = static_cast<int>((t + c * 7) % n);
  a.cage_vertices = 1.2 * Eigen::MatrixXd::Random(m, 3);
  a.cage_faces.resize(2 * m - 4, 3);
  for (cager::Index t = 0; t < a.cage_faces.rows(); ++t)
    for (int c = 0; c < 3; ++c) a.cage_faces(t, c) = static_cast<int>((t + c) % m);
  a.cages.resize(m, 3 * frames);
  for (cager::Index t = 0; t < frames; ++t) {
    Eigen::MatrixXd C = a.cage_vertices;
    C.col(0) += 0.1 * std::sin(0.1 * t) * C.col(1);
    a.cages.middleCols(3 * t, 3) = C;
  }
  return a;
}

/// samba's mesh and cage; cage vertices follow the mean motion of their 20
/// nearest points (see the file comment).
cager::CagerArchive samba_archive() {
  const std::string dir = samba_dir();
  if (dir.empty()) return synthetic_archive(9971, 348, 175);
  const cager::Sequence seq = cager::read_pc2(dir + "/animation.pc2");
  const cager::Mesh mesh = cager::read_obj(dir + "/reference.obj");
  const cager::Mesh cage = cager::read_obj(dir + "/cage.obj");
  cager::CagerArchive a;
  a.reference_points = mesh.V;
  a.reference_faces = mesh.F;
  a.cage_vertices = cage.V;
  a.cage_faces = cage.F;
  const cager::Index n = mesh.V.rows(), m = cage.V.rows(), T = seq.frames();
  a.cages.resize(m, 3 * T);
  const Eigen::MatrixXd P0 = seq.frame(0);
  std::vector<cager::Index> order(static_cast<std::size_t>(n));
  for (cager::Index j = 0; j < m; ++j) {
    const Eigen::VectorXd d = (P0.rowwise() - cage.V.row(j)).rowwise().squaredNorm();
    std::iota(order.begin(), order.end(), cager::Index{0});
    std::partial_sort(order.begin(), order.begin() + 20, order.end(),
                      [&](cager::Index x, cager::Index y) { return d(x) < d(y); });
    for (cager::Index t = 0; t < T; ++t) {
      Eigen::RowVector3d motion = Eigen::RowVector3d::Zero();
      for (int k = 0; k < 20; ++k) {
        const cager::Index i = order[static_cast<std::size_t>(k)];
        motion += seq.X.block(i, 3 * t, 1, 3) - P0.row(i);
      }
      a.cages.block(j, 3 * t, 1, 3) = cage.V.row(j) + motion / 20.0;
    }
  }
  a.fps = seq.fps;
  return a;
}

const cager::CagerArchive& archive() {
  static const cager::CagerArchive a = samba_archive();
  return a;
}

double raw_bytes(const cager::CagerArchive& a) {
  return 12.0 * static_cast<double>(a.reference_points.rows()) * static_cast<double>(a.cages.cols() / 3);
}

void section_counters(benchmark::State& state, const std::string& bytes) {
  const cager::CagerInfo info = cager::describe_cager(bytes, "bench");
  state.counters["file_bytes"] = static_cast<double>(bytes.size());
  state.counters["ratio_vs_pc2"] = static_cast<double>(info.raw_frame_bytes + 32) / static_cast<double>(bytes.size());
  for (const auto& s : info.sections) state.counters[s.tag] = static_cast<double>(s.size);
}

// Pack: raw float32 frame bytes per second; file and section sizes as counters.
void BM_pack_cager(benchmark::State& state) {
  const cager::CagerArchive& a = archive();
  const cager::PackOptions options{.bits = static_cast<int>(state.range(0))};
  std::string bytes;
  for (auto _ : state) {
    bytes = cager::pack_cager(a, options);
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw_bytes(a)));
  section_counters(state, bytes);
}
BENCHMARK(BM_pack_cager)->Arg(8)->Arg(10)->Arg(12)->Arg(14)->Unit(benchmark::kMillisecond)->UseRealTime();

// Unpack (checksums, mesh and every frame's cage): raw frame bytes per second.
void BM_unpack_cager(benchmark::State& state) {
  const cager::CagerArchive& a = archive();
  const std::string bytes = cager::pack_cager(a);
  for (auto _ : state) {
    cager::CagerArchive b = cager::unpack_cager(bytes, "bench");
    benchmark::DoNotOptimize(b.cages.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw_bytes(a)));
  section_counters(state, bytes);
}
BENCHMARK(BM_unpack_cager)->Unit(benchmark::kMillisecond)->UseRealTime();

// Samba's coordinates (9,971 points against its 348-vertex cage.obj, mean
// value coordinates) as a FrameDecoder, and its cage frames from archive().
// Without the data: a synthetic W of the same size whose rows sum to one.
const cager::FrameDecoder& samba_decoder() {
  static const cager::FrameDecoder d = [] {
    const cager::CagerArchive& a = archive();
    if (!samba_dir().empty())
      return cager::make_frame_decoder(a.reference_points, a.cage_vertices, a.cage_faces);
    Eigen::MatrixXd W = Eigen::MatrixXd::Random(a.reference_points.rows(), a.cage_vertices.rows()).cwiseAbs();
    W = W.array().colwise() / W.rowwise().sum().array();
    return cager::make_frame_decoder(W, a.cage_vertices);
  }();
  return d;
}

// Threads: range(0), 0 for OpenMP's default (all cores). Only the benchmark
// sets it; the library never does.
void set_threads(benchmark::State& state) {
  static const int all = omp_get_max_threads();
  omp_set_num_threads(state.range(0) > 0 ? static_cast<int>(state.range(0)) : all);
  state.counters["threads"] = state.range(0) > 0 ? static_cast<double>(state.range(0)) : all;
}

// The goal "decoding a frame under 1 ms", first definition: one frame alone,
// as a player seeking to any frame does (FrameDecoder, float32 W streamed
// once per frame). time_per_frame is the real time of one call.
void BM_decoder_one_frame(benchmark::State& state) {
  set_threads(state);
  const cager::FrameDecoder& d = samba_decoder();
  const cager::CagerArchive& a = archive();
  const cager::Index T = a.cages.cols() / 3;
  Eigen::MatrixXf P;
  cager::Index t = 0;
  for (auto _ : state) {
    cager::decode_frame(d, a.cages.middleCols(3 * t, 3), P);
    benchmark::DoNotOptimize(P.data());
    t = (t + 1) % T;
  }
  state.SetItemsProcessed(state.iterations() * d.points());
  state.counters["time_per_frame"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_decoder_one_frame)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond)->UseRealTime();

// Second definition: every frame of the sequence in one blocked product
// (W read once for all 175 frames), the time divided by the frames, as
// `cager unpack` decodes. time_per_frame = real time / frames.
void BM_decoder_all_frames(benchmark::State& state) {
  set_threads(state);
  const cager::FrameDecoder& d = samba_decoder();
  const cager::CagerArchive& a = archive();
  const cager::Index T = a.cages.cols() / 3;
  for (auto _ : state) {
    Eigen::MatrixXd P = cager::decode_frames(d, a.cages);
    benchmark::DoNotOptimize(P.data());
  }
  state.SetItemsProcessed(state.iterations() * T);
  state.counters["time_per_frame"] = benchmark::Counter(static_cast<double>(state.iterations() * T),
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_decoder_all_frames)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

// Baselines: the float64 products the pipeline's decode() computes.
// One frame's points from its cage: P_t = W C_t with W #P by m (samba's sizes).
// Rows of W sum to one, as cage coordinates do.
void BM_decode_frame(benchmark::State& state) {
  const cager::Index n = state.range(0), m = state.range(1);
  Eigen::MatrixXd W = Eigen::MatrixXd::Random(n, m).cwiseAbs();
  W = W.array().colwise() / W.rowwise().sum().array();
  const Eigen::MatrixXd C = Eigen::MatrixXd::Random(m, 3);
  Eigen::MatrixXd P(n, 3);
  for (auto _ : state) {
    P.noalias() = W * C;
    benchmark::DoNotOptimize(P.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_decode_frame)->Args({9971, 348})->Args({9971, 348 + 692})->Unit(benchmark::kMicrosecond)->UseRealTime();

// Every frame in one product, P = W [C_0 ... C_T-1]: W is read once for all
// frames. Reports frames per second; time per frame = 1 / that.
void BM_decode_all_frames(benchmark::State& state) {
  const cager::Index n = state.range(0), m = state.range(1), frames = state.range(2);
  Eigen::MatrixXd W = Eigen::MatrixXd::Random(n, m).cwiseAbs();
  W = W.array().colwise() / W.rowwise().sum().array();
  const Eigen::MatrixXd C = Eigen::MatrixXd::Random(m, 3 * frames);
  Eigen::MatrixXd P(n, 3 * frames);
  for (auto _ : state) {
    P.noalias() = W * C;
    benchmark::DoNotOptimize(P.data());
  }
  state.SetItemsProcessed(state.iterations() * frames);
}
BENCHMARK(BM_decode_all_frames)->Args({9971, 348, 175})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
