find_package(benchmark REQUIRED)
add_executable(cager_bench
  bench_kernels.cpp
)
target_link_libraries(cager_bench PRIVATE cager benchmark::benchmark OpenMP::OpenMP_CXX)
target_compile_definitions(cager_bench PRIVATE
  CAGER_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
