cmake_minimum_required(VERSION 3.16)
project(pcl_spnerf VERSION 0.1.0 LANGUAGES CXX C)
include(GNUInstallDirs)

# ---------------------------------------------------------------------------
# Options
# ---------------------------------------------------------------------------
option(PCL_SPNERF_BUILD_TESTS      "Build the GoogleTest suite"               ON)
option(PCL_SPNERF_BUILD_APPS       "Build the command-line apps"              ON)
option(PCL_SPNERF_BUILD_BENCHMARKS "Build the Google Benchmark targets"       ON)
option(PCL_SPNERF_BUILD_EXAMPLES   "Build the examples in-tree"               ON)
option(PCL_SPNERF_NATIVE           "Compile the float GEMM kernel for the build machine (-march=native); OFF for a binary that must run on other CPUs" ON)
option(BUILD_SHARED_LIBS           "Build the libpcl_spnerf_<module> libraries as shared libraries" ON)
option(PCL_SPNERF_BUILD_FUZZERS    "Build the libFuzzer targets of fuzz/ (clang only; instruments everything with ASan+UBSan)" OFF)
set(PCL_SPNERF_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH
    "Folder holding the shared real data and oracle fixtures (data/, fixtures/)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Installed apps (and the modules, for each other) find the libpcl_spnerf_<module> libraries in ../lib.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(PclSpnerfDependencies)
include(PclSpnerfCompileOptions)
if(PCL_SPNERF_BUILD_FUZZERS)
  include(PclSpnerfFuzzing)
endif()

add_subdirectory(pcl_spnerf)
if(PCL_SPNERF_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(PCL_SPNERF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PCL_SPNERF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(PCL_SPNERF_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(PCL_SPNERF_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# ---------------------------------------------------------------------------
# Install + package config: find_package(pcl_spnerf [COMPONENTS superpoints ...]) /
# pcl_spnerf::<module>, pcl_spnerf::pcl_spnerf
# ---------------------------------------------------------------------------
include(CMakePackageConfigHelpers)
# (the per-module export sets pcl_spnerf_<module>Targets and the everything target's
# pcl_spnerfTargets are installed by pcl_spnerf/CMakeLists.txt)
string(REPLACE ";" " " PCL_SPNERF_MODULES "${PCL_SPNERF_MODULES}")
configure_package_config_file(cmake/pcl_spnerfConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pcl_spnerfConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_spnerf)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pcl_spnerfConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pcl_spnerfConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/pcl_spnerfConfigVersion.cmake
              cmake/PclSpnerfFindPCL.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_spnerf)
