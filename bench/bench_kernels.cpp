// Google Benchmark kernels of the pipeline's stages. Each kernel reports
// items per second; each section is self-contained.

#include <cager/coordinates/mvc.hpp>
#include <cager/io/obj.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/mesh.hpp>

#include "benchmark_main.hpp"
#include "geodesic_sphere.hpp"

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

using cager::bench::mvc_geodesic_sphere;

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

int main(int argc, char** argv) { return cager::bench::run_benchmarks(argc, argv); }
