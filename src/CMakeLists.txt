# The core library. Sources are listed, never globbed; keep each section sorted.
add_library(cager
  # core
  mesh.cpp
  demo.cpp
  pipeline.cpp
  internal/atomic_file.cpp
  internal/blocked_lu.cpp
  # io
  io/obj.cpp
  io/pc2.cpp
  io/obj_sequence.cpp
  io/npy.cpp
  io/sequence_io.cpp
  # coordinates
  coordinates/coordinates.cpp
  coordinates/mvc.cpp
  # selection
  selection/maxvol.cpp
  # inversion
  inversion/inversion.cpp
  inversion/terms.cpp
  # measures
  measures/measures.cpp
)
add_library(cager::cager ALIAS cager)
target_include_directories(cager PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cager
  PUBLIC Eigen3::Eigen
  PRIVATE OpenMP::OpenMP_CXX cager_warnings)
# Eigen's own products use OpenMP too (the caller sets the thread count).
target_compile_options(cager PRIVATE -march=x86-64-v2)
