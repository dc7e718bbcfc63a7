# The core library. Sources are listed, never globbed; keep each section sorted.
add_library(cager
  # core
  mesh.cpp
  demo.cpp
  pipeline.cpp
  noise.cpp
  internal/atomic_file.cpp
  internal/blocked_lu.cpp
  internal/checks.cpp
  # io
  io/obj.cpp
  io/pc2.cpp
  io/obj_sequence.cpp
  io/npy.cpp
  io/sequence_io.cpp
  io/mdd.cpp
  io/encode_folder.cpp
  io/output_set.cpp
  io/gltf.cpp
  io/gltf_write.cpp
  io/frame_source.cpp
  io/frame_sink.cpp
  # codec
  codec/bytes.cpp
  codec/cager_file.cpp
  codec/decoder.cpp
  codec/face_codec.cpp
  codec/frame_codec.cpp
  codec/pack.cpp
  codec/point_codec.cpp
  codec/prediction.cpp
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
  inversion/corrections.cpp
  inversion/enclose.cpp
  inversion/untangle.cpp
  inversion/lawson.cpp
  inversion/terms.cpp
  inversion/local_rigid.cpp
  # measures
  measures/contacts.cpp
  measures/enclosure.cpp
  measures/fast_winding.cpp
  measures/measures.cpp
  measures/sequence_measures.cpp
  measures/self_intersection.cpp
  measures/validity.cpp
)
add_library(cager::cager ALIAS cager)
# Position-independent, so that the static library links into shared objects
# too (a plugin, a Python module).
set_target_properties(cager PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The public headers are C++20 (designated initialisers in the options).
target_compile_features(cager PUBLIC cxx_std_20)
target_include_directories(cager PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cager
  PUBLIC Eigen3::Eigen $<BUILD_INTERFACE:cager_sanitizers>
  PRIVATE OpenMP::OpenMP_CXX $<BUILD_INTERFACE:cager_warnings> $<BUILD_INTERFACE:cager_arch>)
# Container codecs and glTF parsing stay private to the library.
target_link_libraries(cager PRIVATE zstd::libzstd_shared meshoptimizer::meshoptimizer TinyGLTF::TinyGLTF)
# The encode folder's report.json; public headers never show JSON.
target_link_libraries(cager PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
# The sparse Cholesky of harmonic coordinates; public headers stay Eigen-only.
target_link_libraries(cager PRIVATE CHOLMOD::CHOLMOD)

# Instruction set and Eigen's ABI.
# AVX2 + FMA (-march=x86-64-v3, every x86-64 server of the last decade)
# roughly doubles Eigen's kernels, so cager's own code (this library, the
# cage builder, the CLI, tests and benchmarks) is built for it: cager_arch,
# linked PRIVATE. A consumer's code keeps its own flags; linking cager::arch
# opts it in.
# What must agree between every translation unit that shares Eigen objects
# is Eigen's alignment, and by default Eigen derives it from the instruction
# set (Eigen/src/Core/util/ConfigureVectorization.h and Memory.h): with AVX,
# 32-byte static alignment of fixed-size types (Vector4d, Matrix2d: struct
# layouts and alignas) and a 32-byte heap allocator that stores the malloc
# pointer before each block; without it, 16 bytes and plain malloc/free. A
# MatrixXd allocated in an AVX library and freed in SSE code would then be
# handed to free() at the wrong address. Fixing EIGEN_MAX_ALIGN_BYTES and
# EIGEN_MAX_STATIC_ALIGN_BYTES to 32 for everyone who links cager makes both
# sides use the 32-byte layout and the same allocator, whatever their
# -march: it is the AVX default, so the library's own code is compiled
# exactly as before, and the SSE side only over-aligns. (Fixing them to 16
# would not do: under AVX, Eigen's heap alignment stays 32.) Code built with
# AVX-512 (64-byte ideal alignment) stays compatible too: its heap blocks
# carry the same stored pointer, and the static alignment is pinned.
# A consumer that pins other values itself cannot share matrices with cager.
add_library(cager_arch INTERFACE)
if(CAGER_ARCH)
  target_compile_options(cager_arch INTERFACE -march=${CAGER_ARCH})
endif()
target_compile_definitions(cager PUBLIC EIGEN_MAX_ALIGN_BYTES=32 EIGEN_MAX_STATIC_ALIGN_BYTES=32)
# Eigen's own OpenMP threading off: cager parallelises its work itself (fixed
# row panels, loops over points and frames), and Eigen's threaded GEMM inside
# that gave wrong least-squares cages under clang/libomp with 2 threads and
# thread-count-dependent round-off everywhere. PUBLIC, so that every
# translation unit instantiates Eigen's product templates the same way.
target_compile_definitions(cager PUBLIC EIGEN_DONT_PARALLELIZE)

if(CAGER_BUILD_CAGEGEN)
  add_subdirectory(cagegen)
endif()
