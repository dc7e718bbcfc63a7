# The command-line tool: a thin layer over the library. Parsing lives in
# main.cpp; each subcommand's work is a function in its own file.
add_executable(cager_cli
  main.cpp
  cli_common.cpp
  report.cpp
  cmd_encode.cpp
  cmd_decode.cpp
  cmd_demo.cpp
)
set_target_properties(cager_cli PROPERTIES OUTPUT_NAME cager)
target_include_directories(cager_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cager_cli PRIVATE cager CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  OpenMP::OpenMP_CXX cager_warnings)
