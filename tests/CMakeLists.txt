# One GoogleTest executable per tests/test_*.cpp; each links the library and gtest_main.
# Test data: PCL_SPNERF_SHARED_DIR (../shared by default) and tests/data (in the repo).
include(GoogleTest)
file(GLOB PCL_SPNERF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_library(pcl_spnerf_test_util STATIC ${CMAKE_CURRENT_SOURCE_DIR}/util/test_util.cpp)
target_include_directories(pcl_spnerf_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# the everything target; pcl_io for the tests that write PCD files with PCL (test_io_ply)
target_link_libraries(pcl_spnerf_test_util PUBLIC pcl_spnerf::pcl_spnerf pcl_io GTest::gtest)
target_compile_definitions(pcl_spnerf_test_util PUBLIC
  PCL_SPNERF_SHARED_DIR="${PCL_SPNERF_SHARED_DIR}"
  PCL_SPNERF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PCL_SPNERF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PCL_SPNERF_BINARY_DIR="${PROJECT_BINARY_DIR}")
# A GTEST_SKIP prints "[  SKIPPED ]": ctest then reports the test as skipped (scripts/count_results.sh
# counts it so), not as passed. CMake 3.25's gtest_discover_tests (Debian 12) sets it itself; earlier
# releases in the range this project accepts (3.16 on) may not.
set(PCL_SPNERF_GTEST_SKIPPED "\\[  SKIPPED \\]")
foreach(src ${PCL_SPNERF_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pcl_spnerf_test_util GTest::gtest_main pcl_spnerf_warnings)
  if(name STREQUAL "test_batch" OR name STREQUAL "test_segment_config")
    # pcl_spnerf_batch's runner and the generated run options are app-private libraries
    if(NOT TARGET pcl_spnerf_batch_runner)
      continue()
    endif()
    target_link_libraries(${name} PRIVATE pcl_spnerf_batch_runner pcl_spnerf_app_spec)
  endif()
  if(name STREQUAL "test_fuzz_regressions")
    # Each fuzz/fuzz_<x>.cpp is compiled in (without libFuzzer), its entry points renamed, so
    # the test feeds fuzz/regressions/<x>/* and the seeds of fuzz/corpus/<x>/ to the same code.
    file(GLOB fuzz_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
    set(fuzz_list "")
    foreach(fsrc ${fuzz_sources})
      get_filename_component(fname ${fsrc} NAME_WE)
      target_sources(${name} PRIVATE ${fsrc})
      set_source_files_properties(${fsrc} PROPERTIES COMPILE_DEFINITIONS
        "LLVMFuzzerTestOneInput=${fname}_one;LLVMFuzzerInitialize=${fname}_init")
      string(APPEND fuzz_list "PCL_SPNERF_FUZZ_TARGET(${fname})\n")
    endforeach()
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/fuzz_targets.inc.tmp "${fuzz_list}")
    configure_file(${CMAKE_CURRENT_BINARY_DIR}/fuzz_targets.inc.tmp ${CMAKE_CURRENT_BINARY_DIR}/fuzz_targets.inc COPYONLY)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/fuzz)
  endif()
  if(name MATCHES "^test_superpoints")
    # the naive reference in these tests must round like the port (no FMA)
    target_compile_options(${name} PRIVATE -ffp-contract=off)
  endif()
  if(name MATCHES "^test_viz")
    # VTK renders need an X display: the tests (and their discovery) run through a launcher
    # that starts a private Xvfb (xvfb-run -a) when DISPLAY is unset. One Xvfb at a time.
    set_target_properties(${name} PROPERTIES
      CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_SOURCE_DIR}/tools/with_display.sh)
    gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TEST_PREFIX "viz."
                         DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 RESOURCE_LOCK xvfb LABELS gl
                         SKIP_REGULAR_EXPRESSION "${PCL_SPNERF_GTEST_SKIPPED}")
    continue()
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 SKIP_REGULAR_EXPRESSION "${PCL_SPNERF_GTEST_SKIPPED}")
endforeach()

# Shell-level tests of the apps (exit codes, outputs, no partial files).
file(GLOB PCL_SPNERF_APP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_*.sh)
foreach(script ${PCL_SPNERF_APP_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME app_${name} COMMAND bash ${script}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # exit 77: the script found its check meaningless here (e.g. memory figures of a sanitized
  # build) and says why; ctest reports it skipped, not passed
  set_tests_properties(app_${name} PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 ENVIRONMENT
    "BIN=${PROJECT_BINARY_DIR}/apps;SHARED=${PCL_SPNERF_SHARED_DIR};SRC=${PROJECT_SOURCE_DIR};DATA=${CMAKE_CURRENT_SOURCE_DIR}/data;EXAMPLE_CXX_FLAGS=${CMAKE_CXX_FLAGS};EXAMPLE_LINK_FLAGS=${CMAKE_EXE_LINKER_FLAGS}")
  if(name MATCHES "view")
    set_tests_properties(app_${name} PROPERTIES RESOURCE_LOCK xvfb)
  endif()
  if(name MATCHES "view|install|segment")
    # label gl: they render through VTK / Mesa (see tests/sanitizer/run_ctest.sh)
    set_tests_properties(app_${name} PROPERTIES LABELS gl)
  endif()
endforeach()

# scripts/count_results.sh (the closing line of .ci/run) on hand-made logs.
add_test(NAME count_results_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/count_results_check.sh
         ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})

# Committed generated files (reference data, tables) are what their committed generators write.
add_test(NAME generated_data_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/generated_data_check.sh
         ${PROJECT_SOURCE_DIR})
set_tests_properties(generated_data_check PROPERTIES SKIP_RETURN_CODE 77)

# Every installed header compiles alone against its component (cmake/PclSpnerfHeaderCheck.cmake).
include(${PROJECT_SOURCE_DIR}/cmake/PclSpnerfHeaderCheck.cmake)
pcl_spnerf_add_header_check("${PCL_SPNERF_MODULES}")
add_test(NAME header_check COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target pcl_spnerf_header_check)
set_tests_properties(header_check PROPERTIES TIMEOUT 1800)

# The tree stays clang-formatted (.clang-format; scripts/install_deps.sh installs clang-format).
find_program(PCL_SPNERF_CLANG_FORMAT NAMES clang-format clang-format-14)
if(PCL_SPNERF_CLANG_FORMAT)
  add_test(NAME format_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/format_check.sh
           ${PCL_SPNERF_CLANG_FORMAT} ${PROJECT_SOURCE_DIR})
else()
  message(WARNING "clang-format not found: no format_check test (scripts/install_deps.sh installs it)")
endif()
