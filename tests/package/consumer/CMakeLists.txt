# A program that uses an installed cager the way any other project would:
# find_package(cager) and cager::cager, nothing from cager's source tree.
# scripts/test_package.sh installs cager into a prefix and builds this
# against it (-DCMAKE_PREFIX_PATH=<prefix>).
cmake_minimum_required(VERSION 3.22)
project(cager_consumer LANGUAGES CXX)

# No C++ standard set here: cager::cager asks for the C++20 its headers need.
# CGAL (the cagegen component) warns about any build type but Release.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)

option(CONSUMER_CAGEGEN "Also ask for the cagegen component (the cage builder)" OFF)
if(CONSUMER_CAGEGEN)
  find_package(cager 0.1 REQUIRED COMPONENTS cagegen)
  if(NOT TARGET cager::cagegen)
    message(FATAL_ERROR "find_package(cager COMPONENTS cagegen) gave no cager::cagegen")
  endif()
else()
  find_package(cager 0.1 REQUIRED)
  if(TARGET cager::cagegen)
    message(FATAL_ERROR "cager::cagegen (GPL) is there without being asked for")
  endif()
endif()
foreach(target cager::cager cager::arch)
  if(NOT TARGET ${target})
    message(FATAL_ERROR "the cager package has no ${target} target")
  endif()
endforeach()
# cager's instruction set is opt-in (cager::arch), never forced on this code.
get_target_property(cager_options cager::cager INTERFACE_COMPILE_OPTIONS)
if(cager_options MATCHES "-march")
  message(FATAL_ERROR "cager::cager imposes its -march on its users: ${cager_options}")
endif()
message(STATUS "cager ${cager_VERSION} from ${cager_DIR}")

# The consumer's own code is compiled with its own flags: cager::arch is not
# linked, so this also checks that code built without cager's -march shares
# Eigen matrices with the library safely.
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE cager::cager ${CMAKE_DL_LIBS})
target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)

# A shared object with the static library inside it (a plugin, a Python
# module): it links only if cager is position-independent.
add_library(consumer_module MODULE module.cpp)
target_link_libraries(consumer_module PRIVATE cager::cager)
target_compile_options(consumer_module PRIVATE -Wall -Wextra -Wpedantic -Werror)
add_dependencies(consumer consumer_module)
target_compile_definitions(consumer PRIVATE
  CONSUMER_MODULE_PATH="$<TARGET_FILE:consumer_module>")
