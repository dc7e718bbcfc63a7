# The core library. Sources are listed, never globbed; keep each section sorted.
add_library(cager
  # core
  mesh.cpp
  demo.cpp
  pipeline.cpp
  noise.cpp
  internal/atomic_file.cpp
  internal/blocked_lu.cpp
  internal/output_set.cpp
  # io
  io/obj.cpp
  io/pc2.cpp
  io/obj_sequence.cpp
  io/npy.cpp
  io/sequence_io.cpp
  io/mdd.cpp
  io/gltf.cpp
  # codec
  codec/cager_file.cpp
  codec/decoder.cpp
  # coordinates
  coordinates/coordinates.cpp
  coordinates/green.cpp
  coordinates/harmonic.cpp
  coordinates/mvc.cpp
  # selection
  selection/maxvol.cpp
  selection/rect_maxvol.cpp
  # inversion
  inversion/inversion.cpp
  inversion/lawson.cpp
  inversion/terms.cpp
  # measures
  measures/enclosure.cpp
  measures/fast_winding.cpp
  measures/measures.cpp
  measures/self_intersection.cpp
  measures/validity.cpp
)
add_library(cager::cager ALIAS cager)
target_include_directories(cager PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cager
  PUBLIC Eigen3::Eigen cager_sanitizers
  PRIVATE OpenMP::OpenMP_CXX cager_warnings)
# Container codecs and glTF parsing stay private to the library.
target_link_libraries(cager PRIVATE zstd::libzstd_shared meshoptimizer::meshoptimizer TinyGLTF::TinyGLTF)
# The sparse Cholesky of harmonic coordinates; public headers stay Eigen-only.
target_link_libraries(cager PRIVATE CHOLMOD::CHOLMOD)
# Eigen's own products use OpenMP too (the caller sets the thread count).
# AVX2 + FMA (every x86-64 server of the last decade) roughly doubles Eigen's
# kernels. PUBLIC: Eigen's alignment assumptions must agree in every
# translation unit that shares matrices with the library.
target_compile_options(cager PUBLIC -march=x86-64-v3)
# Eigen's own OpenMP threading off: cager parallelises its work itself (fixed
# row panels, loops over points and frames), and Eigen's threaded GEMM inside
# that gave wrong least-squares cages under clang/libomp with 2 threads and
# thread-count-dependent round-off everywhere. PUBLIC, so that every
# translation unit instantiates Eigen's product templates the same way.
target_compile_definitions(cager PUBLIC EIGEN_DONT_PARALLELIZE)

if(CAGER_BUILD_CAGEGEN)
  add_subdirectory(cagegen)
endif()
