find_package(GTest REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)  # cager_tests, below
include(GoogleTest)

add_library(cager_test_support STATIC
  support/shapes.cpp
)
target_include_directories(cager_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cager_test_support PUBLIC cager cager_arch GTest::gtest PRIVATE cager_warnings)
target_compile_definitions(cager_test_support PUBLIC
  CAGER_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# One executable per library target. Keep the list sorted.
add_executable(cager_tests
  io/test_obj.cpp
  io/test_pc2.cpp
  io/test_npy.cpp
  io/test_obj_sequence.cpp
  io/test_mdd.cpp
  io/test_gltf.cpp
  io/test_encode_folder.cpp
  io/test_output_set.cpp
  io/test_sequence_io.cpp
  io/test_frame_stream.cpp
  codec/test_cager_file.cpp
  codec/test_decoder.cpp
  codec/test_pack.cpp
  codec/test_transfer.cpp
  test_mesh.cpp
  coordinates/test_coordinates.cpp
  coordinates/test_green.cpp
  coordinates/test_harmonic.cpp
  coordinates/test_mvc.cpp
  selection/test_maxvol.cpp
  selection/test_rect_maxvol.cpp
  inversion/test_corrections.cpp
  inversion/test_enclose.cpp
  inversion/test_untangle.cpp
  inversion/test_inversion.cpp
  inversion/test_lawson.cpp
  inversion/test_local_rigid.cpp
  measures/test_contacts.cpp
  measures/test_enclosure.cpp
  measures/test_fast_winding.cpp
  measures/test_measures.cpp
  measures/test_self_intersection.cpp
  measures/test_validity.cpp
  test_pipeline.cpp
  test_stream_encode.cpp
  test_noise.cpp
)
target_link_libraries(cager_tests PRIVATE cager_test_support GTest::gtest_main cager_warnings)
# the glTF tests build their inputs as JSON
target_link_libraries(cager_tests PRIVATE nlohmann_json::nlohmann_json)
# the MVC determinism test sets OpenMP's thread count
target_link_libraries(cager_tests PRIVATE OpenMP::OpenMP_CXX)
# ctest -j runs several test processes on few cores: OpenMP's default
# spin-waiting at barriers then burns the time slices the other processes
# need (the unit label took 4 times as long on 2 cores). Every test here
# waits passively; a user's own run of cager is not affected.
set(CAGER_TEST_ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
gtest_discover_tests(cager_tests DISCOVERY_TIMEOUT 60 TEST_LIST unit_tests)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/unit_labels.cmake
  "set_tests_properties(\${unit_tests} PROPERTIES LABELS \"unit\" ENVIRONMENT ${CAGER_TEST_ENVIRONMENT})\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/unit_labels.cmake)

# Regression tests on ../shared/data (skip when it is absent).
add_executable(cager_regression_tests
  regression/test_datasets.cpp
  regression/test_transfer_data.cpp
  regression/test_validity_data.cpp
)
target_link_libraries(cager_regression_tests PRIVATE cager_test_support GTest::gtest_main cager_warnings)
# (a PROPERTIES list would be flattened to its first label: see cagegen below)
gtest_discover_tests(cager_regression_tests DISCOVERY_TIMEOUT 60 TEST_LIST regression_tests)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/regression_labels.cmake
  "set_tests_properties(\${regression_tests} PROPERTIES LABELS \"regression;data\" ENVIRONMENT ${CAGER_TEST_ENVIRONMENT})\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/regression_labels.cmake)

# CLI tests drive the real binary (not built when CAGER_BUILD_CLI is off).
# Their parts on ../shared/data run unless CAGER_TEST_REAL_DATA is off
# (scripts/sanitize.sh turns it off: under the sanitizers those encodes took
# most of an hour; the Release suite runs them).
option(CAGER_TEST_REAL_DATA "The CLI tests' parts on ../shared/data (gtest ones: label data)" ON)
if(CAGER_TEST_REAL_DATA)
  set(CAGER_CLI_TEST_DATA ${PROJECT_SOURCE_DIR}/../shared/data)
else()
  set(CAGER_CLI_TEST_DATA ${CMAKE_CURRENT_BINARY_DIR}/real-data-off)  # never created: those parts skip
endif()
if(CAGER_BUILD_CLI)
  # One CMake script per area, each with its own scratch folder, all labelled "cli".
  function(cager_cli_test name script)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND}
      -DCAGER=$<TARGET_FILE:cager_cli> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${name}_work
      -DDATA=${CAGER_CLI_TEST_DATA}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/${script})
    set_tests_properties(${name} PROPERTIES LABELS "cli")
  endfunction()
  cager_cli_test(cli run_cli_tests.cmake)
  cager_cli_test(cli_timing run_cli_timing_tests.cmake)
  cager_cli_test(cli_codec run_cli_codec_tests.cmake)
  cager_cli_test(cli_outputs run_cli_outputs_tests.cmake)
  cager_cli_test(cli_numerics run_cli_numerics_tests.cmake)
  cager_cli_test(cli_inputs run_cli_inputs_tests.cmake)
  cager_cli_test(cli_batch run_cli_batch_tests.cmake)
  cager_cli_test(cli_stream run_cli_stream_tests.cmake)
  cager_cli_test(cli_stream_encode run_cli_stream_encode_tests.cmake)
  add_test(NAME cli_report COMMAND ${CMAKE_COMMAND}
    -DCAGER=$<TARGET_FILE:cager_cli> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_report_work -DVIEWER=${CAGER_REPORT_VIEWER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cli_report_tests.cmake)
  set_tests_properties(cli_report PROPERTIES LABELS "cli")
endif()

# The automatic cage builder (its own target: GPL parts of CGAL).
if(CAGER_BUILD_CAGEGEN)
  add_executable(cager_cagegen_tests
    cagegen/test_cage_by_example.cpp
    cagegen/test_cage_size.cpp
    cagegen/test_cagegen.cpp
  )
  target_link_libraries(cager_cagegen_tests PRIVATE cager_cagegen cager_test_support
    GTest::gtest_main cager_warnings)
  # Discovered tests take one label each (their PROPERTIES list is flattened),
  # so the label lists are set by a script ctest runs after discovery.
  gtest_discover_tests(cager_cagegen_tests DISCOVERY_TIMEOUT 60
    TEST_FILTER "-SharedData/*:DatasetCage*" TEST_LIST cagegen_unit_tests)
  gtest_discover_tests(cager_cagegen_tests DISCOVERY_TIMEOUT 60
    TEST_FILTER "SharedData/*:DatasetCage*" TEST_LIST cagegen_data_tests)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/cagegen_labels.cmake
    "set_tests_properties(\${cagegen_unit_tests} PROPERTIES LABELS \"unit;cagegen\" ENVIRONMENT ${CAGER_TEST_ENVIRONMENT})\n"
    "set_tests_properties(\${cagegen_data_tests} PROPERTIES LABELS \"cagegen;data\" ENVIRONMENT ${CAGER_TEST_ENVIRONMENT})\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
    ${CMAKE_CURRENT_BINARY_DIR}/cagegen_labels.cmake)
endif()

# Fuzzing the parsers. The entry points in fuzz/ are libFuzzer targets; the
# driver runs them on seeded mutations of valid files so any compiler fuzzes.
set(CAGER_FUZZ_TARGETS fuzz/fuzz_obj.cpp fuzz/fuzz_pc2.cpp fuzz/fuzz_npy.cpp fuzz/fuzz_mdd.cpp
  fuzz/fuzz_cager.cpp fuzz/fuzz_gltf.cpp)
add_executable(cager_fuzz_driver fuzz/fuzz_driver.cpp ${CAGER_FUZZ_TARGETS})
target_include_directories(cager_fuzz_driver PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(cager_fuzz_driver PRIVATE CAGER_FUZZ_DRIVER)
target_link_libraries(cager_fuzz_driver PRIVATE cager cager_arch cager_warnings)
# fuzz/regression/<parser>/ holds inputs that once failed (crashed, overflowed,
# timed out): each is replayed on every run.
add_test(NAME fuzz COMMAND cager_fuzz_driver 2000 --regression ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regression)
set_tests_properties(fuzz PROPERTIES LABELS "fuzz" TIMEOUT 120)
# With clang: -DCAGER_LIBFUZZER=ON builds cager_fuzz_obj etc. (tests/fuzz/run_fuzz.sh
# configures such a build, seeds a corpus and runs each one).
if(CAGER_LIBFUZZER)
  target_compile_options(cager PRIVATE -fsanitize=fuzzer-no-link)
  foreach(source ${CAGER_FUZZ_TARGETS})
    get_filename_component(name ${source} NAME_WE)
    add_executable(cager_${name} ${source})
    target_include_directories(cager_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_options(cager_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(cager_${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(cager_${name} PRIVATE cager cager_arch cager_warnings)
  endforeach()
endif()

if(CAGER_BUILD_CLI)
  # Optional: Blender reads what cager writes (skipped when Blender is absent).
  add_test(NAME blender COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/run_blender_test.sh
    $<TARGET_FILE:cager_cli> ${CMAKE_CURRENT_BINARY_DIR}/blender_work)
  set_tests_properties(blender PROPERTIES LABELS "blender" SKIP_RETURN_CODE 77 TIMEOUT 300)
  # The add-on: installs from its zip, encodes, edits the cage, decodes.
  add_test(NAME blender_addon_zip COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target cager_blender_addon)
  set_tests_properties(blender_addon_zip PROPERTIES LABELS "blender" FIXTURES_SETUP blender_addon_zip)
  add_test(NAME blender_addon COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/run_addon_test.sh
    $<TARGET_FILE:cager_cli> ${CAGER_ADDON_ZIP} ${CMAKE_CURRENT_BINARY_DIR}/blender_addon_work)
  set_tests_properties(blender_addon PROPERTIES LABELS "blender" SKIP_RETURN_CODE 77 TIMEOUT 300
    FIXTURES_REQUIRED blender_addon_zip)

  # `cager report`'s pages in headless Chromium (skipped without Chromium,
  # node or puppeteer-core; scripts/install_deps.sh installs them). Leaves the
  # screenshot report_browser_work/report-demo.png.
  add_test(NAME report_browser COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/run_report_browser_test.sh
    $<TARGET_FILE:cager_cli> ${CMAKE_CURRENT_BINARY_DIR}/report_browser_work ${PROJECT_SOURCE_DIR})
  set_tests_properties(report_browser PROPERTIES LABELS "browser" SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# The CMake package: this tree's library installed into a temporary prefix
# and used by tests/package/consumer through find_package(cager) (about a
# minute: the consumer's own configure and build). The library-only build
# (CAGER_BUILD_CLI=OFF and the rest) is scripts/test_package.sh without
# arguments, which CI runs. Not under the sanitizers: an installed cager
# carries no sanitizer flags, so a consumer could not link the instrumented
# library.
if(CAGER_INSTALL AND NOT (CAGER_SANITIZE OR CAGER_LIBFUZZER))
  add_test(NAME package COMMAND ${CMAKE_COMMAND} -E env CXX=${CMAKE_CXX_COMPILER}
    bash ${PROJECT_SOURCE_DIR}/scripts/test_package.sh --installed-from ${PROJECT_BINARY_DIR})
  set_tests_properties(package PROPERTIES LABELS "package" TIMEOUT 600)
endif()

# The tests added here (not the discovered ones above): the same passive wait.
get_property(cager_added_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${cager_added_tests} PROPERTIES ENVIRONMENT ${CAGER_TEST_ENVIRONMENT})
