// Google Benchmark kernels of the per-frame cage validity: on a generated
// twisting box (always) and on the horse-gallop encode (skipped when
// ../shared/data is absent). Items are point-frames.

#include <cager/demo.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/measures/fast_winding.hpp>
#include <cager/measures/self_intersection.hpp>
#include <cager/measures/validity.hpp>
#include <cager/pipeline.hpp>

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <memory>
#include <random>
#include <string>

namespace {

struct Animation {
  cager::Mesh cage;
  Eigen::MatrixXd cages;  ///< #V by 3T
  Eigen::MatrixXd Q;      ///< #P by 3T points driven by the cages
  Eigen::MatrixXd X;      ///< #P by 3T reference frames
};

// A box cage of 2 (10 6 + 10 6 + 6 6) 2 = 624 faces twisting about z over 48
// frames, and 8431 points inside it twisted alike (the horse's sizes).
const Animation* twisting_box() {
  static std::unique_ptr<Animation> a = [] {
    auto p = std::make_unique<Animation>();
    p->cage = cager::box_mesh({1.0, 0.6, 0.6}, {10, 6, 6});
    const Eigen::Index n = 8431, T = 48;
    Eigen::MatrixXd P(n, 3);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.95, 0.95);
    for (Eigen::Index i = 0; i < n; ++i) P.row(i) << u(rng), 0.6 * u(rng), 0.6 * u(rng);
    auto twist = [](const Eigen::MatrixXd& V, double a) {
      Eigen::MatrixXd W(V.rows(), 3);
      for (Eigen::Index i = 0; i < V.rows(); ++i)
        W.row(i) = (Eigen::AngleAxisd(a * V(i, 0), Eigen::Vector3d::UnitX()) * V.row(i).transpose()).transpose();
      return W;
    };
    p->cages.resize(p->cage.V.rows(), 3 * T);
    p->Q.resize(n, 3 * T);
    for (Eigen::Index t = 0; t < T; ++t) {
      const double a = 1.5 * static_cast<double>(t) / static_cast<double>(T - 1);
      p->cages.middleCols(3 * t, 3) = twist(p->cage.V, a);
      p->Q.middleCols(3 * t, 3) = twist(P, a);
    }
    p->X = p->Q;
    return p;
  }();
  return a.get();
}

// A dataset's encode with its cage: cage vertices of every frame and the
// decoded points F C_t (null when ../shared/data lacks it).
std::unique_ptr<Animation> encoded(const std::string& name) {
  const std::string dir = std::string(CAGER_SHARED_DATA_DIR) + "/" + name;
  if (!std::filesystem::exists(dir + "/animation.pc2")) return nullptr;
  auto p = std::make_unique<Animation>();
  p->cage = cager::read_obj(dir + "/cage.obj");
  const cager::Sequence seq = cager::read_pc2(dir + "/animation.pc2");
  const cager::EncodeResult e = cager::encode(seq, p->cage.V, p->cage.F, {.compute_measures = false});
  p->cages = e.cages.topRows(p->cage.V.rows());
  p->Q = e.W * e.cages;
  p->X = seq.X;
  return p;
}

// horse-gallop: a cage animation that folds in places.
const Animation* horse() {
  static const std::unique_ptr<Animation> h = encoded("horse-gallop");
  return h.get();
}

// elephant-gallop (42,321 points, 998 faces): its provided cage's animation
// is a tangle (tens of thousands of crossing face pairs a frame, winding
// numbers from -16 to 19), the worst case of both tests.
const Animation* elephant() {
  static const std::unique_ptr<Animation> e = encoded("elephant-gallop");
  return e.get();
}

void run_validity(benchmark::State& state, const Animation* a) {
  if (!a) return state.SkipWithError("the dataset is absent from ../shared/data");
  for (auto _ : state) benchmark::DoNotOptimize(cager::cage_validity(a->cages, a->cage.F, a->Q, a->X));
  state.SetItemsProcessed(state.iterations() * a->Q.size() / 3);
}

void run_winding(benchmark::State& state, const Animation* a) {
  if (!a) return state.SkipWithError("the dataset is absent from ../shared/data");
  const Eigen::Index T = a->Q.cols() / 3;
  for (auto _ : state)
    for (Eigen::Index t = 0; t < T; ++t)
      benchmark::DoNotOptimize(cager::fast_winding_numbers(a->cages.middleCols(3 * t, 3), a->cage.F, a->Q.middleCols(3 * t, 3)));
  state.SetItemsProcessed(state.iterations() * a->Q.size() / 3);
}

void run_exact_one_frame(benchmark::State& state, const Animation* a) {
  if (!a) return state.SkipWithError("the dataset is absent from ../shared/data");
  for (auto _ : state) benchmark::DoNotOptimize(cager::winding_numbers(a->cages.leftCols(3), a->cage.F, a->Q.leftCols(3)));
  state.SetItemsProcessed(state.iterations() * a->Q.rows());
}

void run_self_intersections(benchmark::State& state, const Animation* a) {
  if (!a) return state.SkipWithError("the dataset is absent from ../shared/data");
  const Eigen::Index T = a->cages.cols() / 3;
  for (auto _ : state)
    for (Eigen::Index t = 0; t < T; ++t)
      benchmark::DoNotOptimize(cager::self_intersections(a->cages.middleCols(3 * t, 3), a->cage.F));
  state.SetItemsProcessed(state.iterations() * T);
}

void BM_validity_box(benchmark::State& s) { run_validity(s, twisting_box()); }
void BM_validity_horse(benchmark::State& s) { run_validity(s, horse()); }
void BM_fast_winding_box(benchmark::State& s) { run_winding(s, twisting_box()); }
void BM_fast_winding_horse(benchmark::State& s) { run_winding(s, horse()); }
void BM_exact_winding_one_frame_horse(benchmark::State& s) { run_exact_one_frame(s, horse()); }
void BM_self_intersections_horse(benchmark::State& s) { run_self_intersections(s, horse()); }
void BM_validity_elephant(benchmark::State& s) { run_validity(s, elephant()); }
void BM_fast_winding_elephant(benchmark::State& s) { run_winding(s, elephant()); }
void BM_self_intersections_elephant(benchmark::State& s) { run_self_intersections(s, elephant()); }

}  // namespace

BENCHMARK(BM_validity_box)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_fast_winding_box)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_validity_horse)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_fast_winding_horse)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_self_intersections_horse)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_exact_winding_one_frame_horse)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_validity_elephant)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_fast_winding_elephant)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_self_intersections_elephant)->Unit(benchmark::kMillisecond)->UseRealTime();
