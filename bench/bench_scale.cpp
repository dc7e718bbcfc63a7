// The precomputation at scale (issue 15): MaxVol, least squares and MVC at
// tens of thousands to 100k points and cages of 500 to 2,000 vertices. W is
// the MVC matrix of points uniform in a ball against a geodesic sphere cage
// (10 k^2 + 2 vertices: k = 7, 10, 14 give 492, 1,002 and 1,962), built once
// per size. The largest sizes need several GiB (W, the LU's copy and B over
// every row are each n by m doubles: 1.6 GB at 100k by 1,962).

#include <cager/coordinates/mvc.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/selection/maxvol.hpp>

#include "geodesic_sphere.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <map>
#include <random>
#include <utility>

namespace {

Eigen::MatrixXd points_in_ball(Eigen::Index n) {
  Eigen::MatrixXd P(n, 3);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Eigen::Index i = 0; i < n;) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    if (p.norm() < 1.0) P.row(i++) = 0.95 * p;
  }
  return P;
}

/// W for n points and the geodesic sphere of subdivision k, cached.
const Eigen::MatrixXd& scale_W(Eigen::Index n, int k) {
  static std::map<std::pair<Eigen::Index, int>, Eigen::MatrixXd> cache;
  auto it = cache.find({n, k});
  if (it == cache.end()) {
    const cager::Mesh cage = cager::bench::mvc_geodesic_sphere(k);
    it = cache.emplace(std::make_pair(n, k), cager::mean_value_coordinates(cage.V, cage.F, points_in_ball(n))).first;
  }
  return it->second;
}

// Args: points, sphere subdivision k.
void BM_maxvol_scale(benchmark::State& state) {
  const Eigen::MatrixXd& W = scale_W(state.range(0), static_cast<int>(state.range(1)));
  cager::MaxVolResult r;
  for (auto _ : state) r = cager::maxvol(W);
  state.counters["m"] = static_cast<double>(W.cols());
  state.counters["swaps"] = static_cast<double>(r.iterations);
}
BENCHMARK(BM_maxvol_scale)->Args({42000, 7})->Args({100000, 10})->Args({100000, 14})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// Full least squares without regularization: the thin SVD of all of W.
void BM_lsq_precompute_scale(benchmark::State& state) {
  const Eigen::MatrixXd& W = scale_W(state.range(0), static_cast<int>(state.range(1)));
  cager::InversionOptions o;
  o.regularization = cager::Regularization::none;
  for (auto _ : state) benchmark::DoNotOptimize(cager::precompute_inverse(W, {}, o));
  state.counters["m"] = static_cast<double>(W.cols());
}
BENCHMARK(BM_lsq_precompute_scale)->Args({42000, 7})->Args({100000, 10})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// MVC of 100k points against 980 cage faces (k = 7): point-faces per second.
void BM_mvc_scale(benchmark::State& state) {
  const cager::Mesh cage = cager::bench::mvc_geodesic_sphere(static_cast<int>(state.range(1)));
  const Eigen::MatrixXd P = points_in_ball(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(cager::mean_value_coordinates(cage.V, cage.F, P));
  state.counters["faces"] = static_cast<double>(cage.F.rows());
  state.counters["point_faces_per_s"] = benchmark::Counter(
      static_cast<double>(P.rows() * cage.F.rows()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_mvc_scale)->Args({100000, 7})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
