// The automatic cage builder on real captures: wrap, simplify and check, end
// to end, with the default options of `cager cage`. Goals on a 2-core
// machine: horse-gallop under 10 s, elephant-gallop (42k points) under 60 s.
// Datasets come from ../shared/data; a missing one is skipped.

#include <cager/cagegen/cage_by_example.hpp>
#include <cager/cagegen/cagegen.hpp>
#include <cager/errors.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include "benchmark_main.hpp"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

namespace {

void build_dataset_cage(benchmark::State& state, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(CAGER_SHARED_DATA_DIR) / name;
  if (!std::filesystem::exists(dir / "reference.obj")) {
    state.SkipWithError(("dataset " + name + " is absent").c_str());
    for (auto _ : state) {
    }
    return;
  }
  const cager::Mesh mesh = cager::read_obj((dir / "reference.obj").string());
  cager::CageGenOptions options;
  options.target_vertices = state.range(0);
  options.separate_parts = state.range(1) != 0;
  cager::CageGenResult result;
  for (auto _ : state) {
    result = cager::build_cage(mesh.V, mesh.F, options);
    benchmark::DoNotOptimize(result.C.data());
  }
  state.SetItemsProcessed(state.iterations() * mesh.V.rows());
  state.counters["points"] = static_cast<double>(mesh.V.rows());
  state.counters["cage_vertices"] = static_cast<double>(result.C.rows());
  state.counters["volume_ratio"] = result.measures.volume_ratio;
  state.counters["wrap_ms"] = result.timings.wrap;
  state.counters["simplify_ms"] = result.timings.simplify;
  state.counters["check_ms"] = result.timings.check;
}

/// Caging by example (default options: lsq encodes, 4 rounds) on the
/// dataset's animation. Goal on a 2-core machine: horse-gallop under 60 s.
void cage_by_example_dataset(benchmark::State& state, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(CAGER_SHARED_DATA_DIR) / name;
  if (!std::filesystem::exists(dir / "animation.pc2")) {
    state.SkipWithError(("dataset " + name + " is absent").c_str());
    for (auto _ : state) {
    }
    return;
  }
  const cager::Mesh mesh = cager::read_obj((dir / "reference.obj").string());
  const cager::Sequence seq = cager::read_pc2((dir / "animation.pc2").string());
  cager::CageByExampleOptions options;
  options.cage.target_vertices = state.range(0);
  cager::CageByExampleResult result;
  for (auto _ : state) {
    result = cager::cage_by_example(mesh.V, mesh.F, seq, options);
    benchmark::DoNotOptimize(result.cage.C.data());
  }
  const auto& plain = result.trace.front();
  const auto& best = result.trace[static_cast<std::size_t>(result.chosen)];
  state.counters["cage_vertices"] = static_cast<double>(result.cage.C.rows());
  state.counters["linf_plain"] = plain.linf_max;
  state.counters["linf_example"] = best.linf_max;
  state.counters["l2_plain"] = plain.l2_mean;
  state.counters["l2_example"] = best.l2_mean;
  state.counters["invalid_frames"] = static_cast<double>(best.frames_invalid);
}

void BM_CageHorseGallop(benchmark::State& state) { build_dataset_cage(state, "horse-gallop"); }
void BM_CageByExampleHorseGallop(benchmark::State& state) {
  cage_by_example_dataset(state, "horse-gallop");
}
void BM_CageElephantGallop(benchmark::State& state) { build_dataset_cage(state, "elephant-gallop"); }

BENCHMARK(BM_CageHorseGallop)
    ->ArgNames({"vertices", "separate"})
    ->Args({cager::CageGenOptions{}.target_vertices, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_CageByExampleHorseGallop)
    ->ArgNames({"vertices"})
    ->Arg(cager::CageGenOptions{}.target_vertices)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_CageElephantGallop)
    ->ArgNames({"vertices", "separate"})
    ->Args({cager::CageGenOptions{}.target_vertices, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) { return cager::bench::run_benchmarks(argc, argv); }
