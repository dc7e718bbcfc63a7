cmake_minimum_required(VERSION 3.22)
project(cager VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Everything is on when cager is the top-level project. Under add_subdirectory
# only the library is built by default: the parent does not need the tool's,
# the tests' or the cage builder's dependencies.
option(CAGER_BUILD_CLI "Build the command-line tool (needs CLI11, fmt, nlohmann_json)" ${PROJECT_IS_TOP_LEVEL})
option(CAGER_BUILD_TESTS "Build the GoogleTest suite (needs GoogleTest, nlohmann_json)" ${PROJECT_IS_TOP_LEVEL})
option(CAGER_BUILD_BENCH "Build the Google Benchmark kernels" ${PROJECT_IS_TOP_LEVEL})
# The automatic cage builder and `cager cage` (GPL parts of CGAL); the core
# library never depends on it.
option(CAGER_BUILD_CAGEGEN "Build the automatic cage builder (uses GPL parts of CGAL)" ${PROJECT_IS_TOP_LEVEL})
# The Python module `cager` (pybind11, python/); the module links the core
# library only, so it stays under the library's licence.
option(CAGER_BUILD_PYTHON "Build the Python module (needs python3-dev, pybind11, numpy)" ${PROJECT_IS_TOP_LEVEL})
option(CAGER_INSTALL "Generate the install rules and the CMake package" ${PROJECT_IS_TOP_LEVEL})
# The instruction set cager's own code is compiled for (-march=VALUE; empty:
# the compiler's default). It never reaches a consumer's code: see
# "Instruction set and Eigen's ABI" in src/CMakeLists.txt.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_cager_default_arch x86-64-v3)
else()
  set(_cager_default_arch "")
endif()
set(CAGER_ARCH "${_cager_default_arch}" CACHE STRING
  "-march for cager's own code (empty: the compiler's default)")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)  # the install folders, also named in the targets' usage requirements

# The library's own dependencies (cmake/cagerConfig.cmake.in finds the same
# ones for an installed cager). The CLI's, the tests' and the cage builder's
# are found in their own folders, only when they are built.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(zstd REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(TinyGLTF REQUIRED)
# Header-only, and only for the library's own build (the report.json of an
# encode folder, cager/io/encode_folder.hpp): public headers never show JSON
# and the installed package does not need it.
find_package(nlohmann_json 3.10 REQUIRED)
# SuiteSparse 5 has no CMake config: cmake/FindCHOLMOD.cmake.
find_package(CHOLMOD REQUIRED)

# Flags are set per target through these interface libraries, never globally.
# Warnings apply to cager's own code only: third-party headers come in through
# imported targets, whose include folders are SYSTEM, so they stay quiet.
option(CAGER_WERROR "Turn warnings in cager's own code into errors (CI sets it)" OFF)
# cager_warnings and cager_sanitizers (below) are linked as
# $<BUILD_INTERFACE:...>: an installed cager carries neither.
add_library(cager_warnings INTERFACE)
target_compile_options(cager_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(CAGER_WERROR)
  target_compile_options(cager_warnings INTERFACE -Werror)
endif()

# AddressSanitizer + UndefinedBehaviorSanitizer for everything that links the
# library (the CI sanitizer run, and the libFuzzer build of tests/fuzz). Any
# report aborts: a leak or undefined behaviour is a bug, never a warning.
option(CAGER_SANITIZE "Build with -fsanitize=address,undefined (g++ or clang)" OFF)
option(CAGER_LIBFUZZER "Build a libFuzzer binary per parser (clang only; implies CAGER_SANITIZE)" OFF)
add_library(cager_sanitizers INTERFACE)
if(CAGER_SANITIZE OR CAGER_LIBFUZZER)
  target_compile_options(cager_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(cager_sanitizers INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(src)
if(CAGER_BUILD_CLI)
  add_subdirectory(app)
  add_subdirectory(blender)
endif()

if(CAGER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CAGER_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(CAGER_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(CAGER_INSTALL)
  include(cmake/install.cmake)
endif()
