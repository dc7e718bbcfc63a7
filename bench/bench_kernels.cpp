// Google Benchmark kernels of the pipeline's stages. Each kernel reports
// items per second; each section is self-contained.

#include <cager/coordinates/mvc.hpp>
#include <cager/io/obj.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/mesh.hpp>

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <tuple>
#include <vector>

// ---------------------------------------------------------------------------
// Mean value coordinates: points per second.
namespace {

// Geodesic sphere of radius 1: each icosahedron face split into n^2 triangles,
// 10 n^2 + 2 vertices (n = 6: 362 vertices, 720 triangles, close to the
// real cages' ~350 vertices), outward oriented.
cager::Mesh mvc_geodesic_sphere(int n) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const std::vector<Eigen::Vector3d> ico = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                            {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                            {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  const std::vector<std::array<int, 3>> faces = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  // Weld lattice points shared by neighbouring faces by their rounded position.
  std::map<std::tuple<long, long, long>, int> index;
  std::vector<Eigen::Vector3d> verts;
  auto vertex = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p.normalized();
    const auto key = std::make_tuple(std::lround(q.x() * 1e9), std::lround(q.y() * 1e9),
                                     std::lround(q.z() * 1e9));
    const auto [it, inserted] = index.try_emplace(key, static_cast<int>(verts.size()));
    if (inserted) verts.push_back(q);
    return it->second;
  };
  std::vector<std::array<int, 3>> tris;
  for (const auto& f : faces) {
    const Eigen::Vector3d &a = ico[f[0]], &b = ico[f[1]], &c = ico[f[2]];
    auto at = [&](int i, int j) {  // lattice point a + i/n (b - a) + j/n (c - a)
      return vertex(a + (static_cast<double>(i) / n) * (b - a) +
                    (static_cast<double>(j) / n) * (c - a));
    };
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        tris.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
        if (i + j + 1 < n) tris.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
      }
  }
  cager::Mesh m;
  m.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (std::size_t i = 0; i < verts.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = verts[i];
  m.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t i = 0; i < tris.size(); ++i)
    for (int k = 0; k < 3; ++k) m.F(static_cast<Eigen::Index>(i), k) = tris[i][k];
  return m;
}

void BM_mvc(benchmark::State& state) {
  const cager::Mesh cage = mvc_geodesic_sphere(6);
  // As many points as the horse, uniform in the ball of radius 0.95 (fixed seed).
  const Eigen::Index n = 8431;
  Eigen::MatrixXd P(n, 3);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Eigen::Index i = 0; i < n;) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    if (p.norm() < 1.0) P.row(i++) = 0.95 * p;
  }
  for (auto _ : state) benchmark::DoNotOptimize(cager::mean_value_coordinates(cage.V, cage.F, P));
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["cage_vertices"] = static_cast<double>(cage.V.rows());
  state.counters["cage_triangles"] = static_cast<double>(cage.F.rows());
}
BENCHMARK(BM_mvc)->Unit(benchmark::kMillisecond)->UseRealTime();

struct HorseGallop {
  cager::Mesh cage, mesh;
};

/// Times kernel(cage, points) on horse-gallop's reference cage and frame-0
/// vertices, one item a point; returns the data for the counters, or nothing
/// (the benchmark skipped) when it is absent.
template <typename Kernel>
std::optional<HorseGallop> time_on_horse_gallop(benchmark::State& state, Kernel kernel) {
  const std::filesystem::path dir = std::filesystem::path(CAGER_SHARED_DATA_DIR) / "horse-gallop";
  std::error_code ec;
  if (!std::filesystem::exists(dir / "cage.obj", ec) ||
      !std::filesystem::exists(dir / "reference.obj", ec)) {
    state.SkipWithError("horse-gallop data absent");
    return std::nullopt;
  }
  HorseGallop h{cager::read_obj((dir / "cage.obj").string()), cager::read_obj((dir / "reference.obj").string())};
  for (auto _ : state) benchmark::DoNotOptimize(kernel(h.cage, h.mesh.V));
  state.SetItemsProcessed(state.iterations() * h.mesh.V.rows());
  return h;
}

// The real case: horse-gallop's frame-0 vertices against its reference cage.
void BM_mvc_horse_gallop(benchmark::State& state) {
  const auto h = time_on_horse_gallop(state, [](const cager::Mesh& cage, const Eigen::MatrixXd& P) {
    return cager::mean_value_coordinates(cage.V, cage.F, P);
  });
  if (!h) return;
  state.counters["cage_vertices"] = static_cast<double>(h->cage.V.rows());
  state.counters["cage_triangles"] = static_cast<double>(h->cage.F.rows());
}
BENCHMARK(BM_mvc_horse_gallop)->Unit(benchmark::kMillisecond)->UseRealTime();

// Generalized winding numbers of horse-gallop's reference points against its
// cage: the per-frame cost of a cage validity check.
void BM_enclosure_horse_gallop(benchmark::State& state) {
  const auto h = time_on_horse_gallop(state, [](const cager::Mesh& cage, const Eigen::MatrixXd& P) {
    return cager::enclosure(cage.V, cage.F, P);
  });
  if (!h) return;
  state.counters["point_faces_per_s"] = benchmark::Counter(
      static_cast<double>(h->mesh.V.rows() * h->cage.F.rows()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_enclosure_horse_gallop)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
