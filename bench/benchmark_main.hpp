#pragma once
// The main() of the Google Benchmark programs: run with the memory settings
// of the `cager` program (cager/process_memory.hpp), so that the kernels are
// timed as the program runs them.

#include <cager/process_memory.hpp>

#include <benchmark/benchmark.h>

namespace cager::bench {

inline int run_benchmarks(int argc, char** argv) {
  tune_process_memory(argv);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace cager::bench
