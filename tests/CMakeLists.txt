find_package(GTest REQUIRED)
include(GoogleTest)

add_library(cager_test_support STATIC
  support/shapes.cpp
)
target_include_directories(cager_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cager_test_support PUBLIC cager GTest::gtest PRIVATE cager_warnings)
target_compile_definitions(cager_test_support PUBLIC
  CAGER_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# One executable per library target. Keep the list sorted.
add_executable(cager_tests
  io/test_obj.cpp
  io/test_pc2.cpp
  io/test_npy.cpp
  io/test_obj_sequence.cpp
  test_mesh.cpp
  coordinates/test_mvc.cpp
  selection/test_maxvol.cpp
  inversion/test_inversion.cpp
  measures/test_measures.cpp
  test_pipeline.cpp
)
target_link_libraries(cager_tests PRIVATE cager_test_support GTest::gtest_main cager_warnings)
gtest_discover_tests(cager_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")

# Regression tests on ../shared/data (skip when it is absent).
add_executable(cager_regression_tests
  regression/test_datasets.cpp
)
target_link_libraries(cager_regression_tests PRIVATE cager_test_support GTest::gtest_main cager_warnings)
gtest_discover_tests(cager_regression_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "regression;data")

# CLI tests drive the real binary.
add_test(NAME cli COMMAND ${CMAKE_COMMAND}
  -DCAGER=$<TARGET_FILE:cager_cli> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_work
  -DDATA=${PROJECT_SOURCE_DIR}/../shared/data
  -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cli_tests.cmake)
set_tests_properties(cli PROPERTIES LABELS "cli")
