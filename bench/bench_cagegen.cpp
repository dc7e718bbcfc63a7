// The automatic cage builder on real captures: wrap, simplify and check, end
// to end, with the default options of `cager cage`. Goals on a 2-core
// machine: horse-gallop under 10 s, elephant-gallop (42k points) under 60 s.
// Datasets come from ../shared/data; a missing one is skipped.

#include <cager/cagegen/cagegen.hpp>
#include <cager/errors.hpp>
#include <cager/io/obj.hpp>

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

void BM_CageHorseGallop(benchmark::State& state) { build_dataset_cage(state, "horse-gallop"); }
void BM_CageElephantGallop(benchmark::State& state) { build_dataset_cage(state, "elephant-gallop"); }

BENCHMARK(BM_CageHorseGallop)
    ->ArgNames({"vertices", "separate"})
    ->Args({cager::CageGenOptions{}.target_vertices, 0})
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

BENCHMARK_MAIN();
