find_package(benchmark REQUIRED)
add_executable(cager_bench
  bench_kernels.cpp
  bench_coordinates.cpp
  bench_pipeline.cpp
  bench_codec.cpp
  bench_validity.cpp
  bench_scale.cpp
)
target_link_libraries(cager_bench PRIVATE cager cager_arch benchmark::benchmark OpenMP::OpenMP_CXX)
target_compile_definitions(cager_bench PRIVATE
  CAGER_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# The long-capture generator and reader of the streaming benchmark
# (docs/benchmarks.md, "Streaming a long capture").
add_executable(make_long_sequence make_long_sequence.cpp)
target_link_libraries(make_long_sequence PRIVATE cager)

# The automatic cage builder on real data (its own executable: GPL parts of CGAL).
if(CAGER_BUILD_CAGEGEN)
  add_executable(cager_cagegen_bench
    bench_cagegen.cpp
  )
  target_link_libraries(cager_cagegen_bench PRIVATE cager_cagegen cager_arch benchmark::benchmark)
  target_compile_definitions(cager_cagegen_bench PRIVATE
    CAGER_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
endif()
