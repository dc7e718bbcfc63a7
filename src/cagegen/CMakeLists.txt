# The automatic cage builder. Its own target because the CGAL packages it
# uses (Alpha_wrap_3, Surface_mesh_simplification) are GPL: the core library
# `cager` never links it. CGAL stays in the three *.cpp files that include it.
find_package(CGAL REQUIRED)

add_library(cager_cagegen
  cage_by_example.cpp
  cage_size.cpp
  cagegen.cpp
  checks.cpp
  simplify.cpp
  wrap.cpp
)
add_library(cager::cagegen ALIAS cager_cagegen)
set_target_properties(cager_cagegen PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(cager_cagegen PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(cager_cagegen
  PUBLIC cager
  PRIVATE CGAL::CGAL OpenMP::OpenMP_CXX $<BUILD_INTERFACE:cager_warnings> $<BUILD_INTERFACE:cager_arch>)
