// Google Benchmark kernels of Green and harmonic coordinates. Points per
// second; the harmonic kernels also report their stages (ms), the grid's
// unknowns and the process's peak resident memory.

#include <cager/coordinates/coordinates.hpp>
#include <cager/coordinates/green.hpp>
#include <cager/coordinates/harmonic.hpp>
#include <cager/io/obj.hpp>

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <sys/resource.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>

namespace {

// Latitude-longitude sphere of radius 1 with `rings` rings of `segments`
// vertices and two poles, outward oriented: rings = 18, segments = 20 gives
// 362 vertices and 720 triangles, the size of the datasets' cages.
cager::Mesh uv_sphere(int rings, int segments) {
  cager::Mesh m;
  m.V.resize(rings * segments + 2, 3);
  for (int r = 0; r < rings; ++r) {
    const double theta = std::numbers::pi * (r + 1) / (rings + 1);
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * std::numbers::pi * s / segments;
      m.V.row(r * segments + s) << std::sin(theta) * std::cos(phi),
          std::sin(theta) * std::sin(phi), std::cos(theta);
    }
  }
  const int north = rings * segments, south = north + 1;
  m.V.row(north) << 0, 0, 1;
  m.V.row(south) << 0, 0, -1;
  m.F.resize(2 * segments * rings, 3);
  int f = 0;
  for (int s = 0; s < segments; ++s) {
    const int t = (s + 1) % segments;
    m.F.row(f++) << north, s, t;
    m.F.row(f++) << south, (rings - 1) * segments + t, (rings - 1) * segments + s;
    for (int r = 0; r + 1 < rings; ++r) {
      const int a = r * segments + s, b = r * segments + t;
      m.F.row(f++) << a, a + segments, b;
      m.F.row(f++) << b, a + segments, b + segments;
    }
  }
  return m;
}

// n points uniform in the ball of radius r (fixed seed).
Eigen::MatrixXd points_in_ball(Eigen::Index n, double r) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd P(n, 3);
  for (Eigen::Index i = 0; i < n;) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    if (p.norm() < 1.0) P.row(i++) = r * p.transpose();
  }
  return P;
}

bool load_dataset(benchmark::State& state, const std::string& name, cager::Mesh& cage,
                  cager::Mesh& mesh) {
  const std::filesystem::path dir = std::filesystem::path(CAGER_SHARED_DATA_DIR) / name;
  if (!std::filesystem::exists(dir / "cage.obj")) {
    state.SkipWithError((name + " data absent").c_str());
    return false;
  }
  cage = cager::read_obj((dir / "cage.obj").string());
  mesh = cager::read_obj((dir / "reference.obj").string());
  return true;
}

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

// ---------------------------------------------------------------------------
// Green coordinates, horse-sized: 8,431 points against a 362-vertex cage.
void BM_green(benchmark::State& state) {
  const cager::Mesh cage = uv_sphere(18, 20);
  const Eigen::MatrixXd P = points_in_ball(8431, 0.95);
  for (auto _ : state) {
    Eigen::MatrixXd G = cager::green_coordinates(cage.V, cage.F, P);
    benchmark::DoNotOptimize(G.data());
  }
  state.SetItemsProcessed(state.iterations() * P.rows());
  state.counters["cage_faces"] = static_cast<double>(cage.F.rows());
}
BENCHMARK(BM_green)->Unit(benchmark::kMillisecond)->UseRealTime();

// The real case: horse-gallop's frame-0 vertices against its reference cage.
void BM_green_horse_gallop(benchmark::State& state) {
  cager::Mesh cage, mesh;
  if (!load_dataset(state, "horse-gallop", cage, mesh)) return;
  for (auto _ : state) {
    Eigen::MatrixXd G = cager::green_coordinates(cage.V, cage.F, mesh.V);
    benchmark::DoNotOptimize(G.data());
  }
  state.SetItemsProcessed(state.iterations() * mesh.V.rows());
}
BENCHMARK(BM_green_horse_gallop)->Unit(benchmark::kMillisecond)->UseRealTime();

// ---------------------------------------------------------------------------
// Harmonic coordinates at the default resolution, stage by stage.
void harmonic_kernel(benchmark::State& state, const cager::Mesh& cage, const Eigen::MatrixXd& P,
                     int resolution) {
  cager::HarmonicResult r;
  double setup = 0, factor = 0, solve = 0, interpolation = 0;
  for (auto _ : state) {
    r = cager::compute_harmonic_coordinates(cage.V, cage.F, P, {.resolution = resolution});
    benchmark::DoNotOptimize(r.W.data());
    setup += r.setup_ms;
    factor += r.factorisation_ms;
    solve += r.solve_ms;
    interpolation += r.interpolation_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations() * P.rows());
  state.counters["setup_ms"] = setup / n;
  state.counters["factor_ms"] = factor / n;
  state.counters["solve_ms"] = solve / n;
  state.counters["interp_ms"] = interpolation / n;
  state.counters["unknowns"] = static_cast<double>(r.interior_nodes);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

// The real case at the default resolution: horse-gallop's frame-0 vertices
// against its reference cage.
void BM_harmonic(benchmark::State& state) {
  cager::Mesh cage, mesh;
  if (!load_dataset(state, "horse-gallop", cage, mesh)) return;
  harmonic_kernel(state, cage, mesh.V, cager::CoordinatesOptions{}.harmonic.resolution);
}
BENCHMARK(BM_harmonic)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// A cage that fills its box (a sphere: about half the grid is inside, against
// a few per cent for the thin horse) at the resolutions given: the direct
// solver's cost grows about as the square of the unknowns.
void BM_harmonic_sphere(benchmark::State& state) {
  const cager::Mesh cage = uv_sphere(18, 20);
  const Eigen::MatrixXd P = points_in_ball(8431, 0.95);
  harmonic_kernel(state, cage, P, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_harmonic_sphere)->Arg(16)->Arg(32)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

void BM_harmonic_samba(benchmark::State& state) {
  cager::Mesh cage, mesh;
  if (!load_dataset(state, "samba", cage, mesh)) return;
  harmonic_kernel(state, cage, mesh.V, cager::CoordinatesOptions{}.harmonic.resolution);
}
BENCHMARK(BM_harmonic_samba)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
