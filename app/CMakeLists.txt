# The command-line tool: a thin layer over the library. Parsing lives in
# main.cpp; each subcommand's work is a function in its own file. Its
# dependencies are its own: a library-only build (CAGER_BUILD_CLI=OFF)
# never looks for them.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)

add_executable(cager_cli
  main.cpp
  cli_common.cpp
  inputs.cpp
  report.cpp
  quality.cpp
  cmd_encode.cpp
  cmd_decode.cpp
  stream_decode.cpp
  cmd_demo.cpp
  cmd_batch.cpp
  cmd_bench.cpp
  cmd_codec.cpp
  cmd_coords.cpp
  cmd_spectra.cpp
  cmd_compare.cpp svg_plot.cpp
  study.cpp
  cmd_report.cpp report_page.cpp ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp
)
# `cager report`'s page: web/ (committed) and three.js from npm (web/node_modules,
# `npm ci --prefix web`), embedded into a generated source.
set(CAGER_WEB_MODULES "${PROJECT_SOURCE_DIR}/web/node_modules" CACHE PATH
    "node_modules folder holding three (npm ci --prefix web)")
include(EmbedWebAssets)
cager_embed_web_assets(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp
                       WEB ${PROJECT_SOURCE_DIR}/web MODULES ${CAGER_WEB_MODULES})
# build/cager, the path the README and scripts use.
set_target_properties(cager_cli PROPERTIES OUTPUT_NAME cager RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_include_directories(cager_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cager_cli PRIVATE cager CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  OpenMP::OpenMP_CXX cager_warnings cager_arch)

# `cager cage` needs the automatic cage builder (GPL parts of CGAL).
if(CAGER_BUILD_CAGEGEN)
  target_sources(cager_cli PRIVATE cmd_cage.cpp cage_size_search.cpp)
  target_link_libraries(cager_cli PRIVATE cager_cagegen)
  target_compile_definitions(cager_cli PRIVATE CAGER_WITH_CAGEGEN)
endif()
