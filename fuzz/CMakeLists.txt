# libFuzzer targets (PCL_SPNERF_BUILD_FUZZERS=ON, clang only; see cmake/PclSpnerfFuzzing.cmake
# and fuzz/README.md). One executable fuzz_<name> per fuzz_<name>.cpp, plus fuzz_make_seeds,
# which writes binary seed files with the library's own writers.
#
# The targets link pcl_spnerf_fuzzcore: the library sources the parsers need, compiled again
# with the fuzzing flags (the PCL-heavy modules -- superpoints, merging, viz, pipeline, CLIP
# model -- are not needed and would triple the build time of this configuration).
set(PCL_SPNERF_FUZZCORE_SOURCES
  clip/safetensors.cpp clip/text_clean.cpp clip/tokenizer.cpp clip/clip_config.cpp
  common/atomic_file.cpp common/binary_io.cpp common/config_table.cpp common/resources.cpp kernels/sgemm_kernel.cpp
  eval/label_io.cpp eval/metrics.cpp
  io/camera.cpp io/dataset.cpp io/dataset_formats.cpp io/image.cpp io/npy.cpp io/ply.cpp io/posed_image_set.cpp
  field/adam.cpp field/field_common.cpp field/hash_grid.cpp field/language_network.cpp field/losses.cpp
  field/mlp.cpp field/occupancy_grid.cpp field/radiance_field.cpp field/rays.cpp field/sh_encoding.cpp
  field/render.cpp field/volume_rendering.cpp
  language/language_field.cpp language/consistency_loss.cpp language/language_loss.cpp
  merging/superpoint_relevancy.cpp merging/relevancy.cpp)
if(EXISTS ${PROJECT_SOURCE_DIR}/pcl_spnerf/src/features/cached_extractor.cpp)
  list(APPEND PCL_SPNERF_FUZZCORE_SOURCES features/cached_extractor.cpp features/feature_extractor.cpp
                                          simulation/simulated_extractor.cpp)
endif()
list(TRANSFORM PCL_SPNERF_FUZZCORE_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/pcl_spnerf/src/)
add_library(pcl_spnerf_fuzzcore STATIC ${PCL_SPNERF_FUZZCORE_SOURCES})
# As in pcl_spnerf/CMakeLists.txt: the tokenizer finds the source tree's vocabulary by an
# absolute path (source properties are per directory, so it is set here again).
set_property(SOURCE ${PROJECT_SOURCE_DIR}/pcl_spnerf/src/clip/tokenizer.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  PCL_SPNERF_CLIP_VOCAB_SOURCE_PATH="${PROJECT_SOURCE_DIR}/pcl_spnerf/data/bpe_simple_vocab_16e6.txt.gz")
# As in pcl_spnerf/CMakeLists.txt: stb_image_write (in image.cpp) left-shifts negative ints.
set_property(SOURCE ${PROJECT_SOURCE_DIR}/pcl_spnerf/src/io/image.cpp APPEND PROPERTY COMPILE_OPTIONS -fno-sanitize=shift-base)
target_include_directories(pcl_spnerf_fuzzcore PUBLIC ${PROJECT_SOURCE_DIR}/pcl_spnerf/include)
target_include_directories(pcl_spnerf_fuzzcore SYSTEM PRIVATE ${STB_INCLUDE_DIR})
target_compile_definitions(pcl_spnerf_fuzzcore PUBLIC EIGEN_MAX_ALIGN_BYTES=16)
target_link_libraries(pcl_spnerf_fuzzcore PUBLIC pcl_common Eigen3::Eigen OpenMP::OpenMP_CXX
  nlohmann_json::nlohmann_json Threads::Threads ZLIB::ZLIB PkgConfig::RE2)

file(GLOB PCL_SPNERF_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(PCL_SPNERF_FUZZ_TARGETS "")
foreach(src ${PCL_SPNERF_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pcl_spnerf_fuzzcore)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,${PCL_SPNERF_FUZZ_SANITIZERS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,${PCL_SPNERF_FUZZ_SANITIZERS})
  list(APPEND PCL_SPNERF_FUZZ_TARGETS ${name})
endforeach()
add_executable(make_fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE pcl_spnerf_fuzzcore)
add_custom_target(fuzzers DEPENDS ${PCL_SPNERF_FUZZ_TARGETS} make_fuzz_seeds)

# Short bounded runs as ctest entries (ctest --test-dir build-fuzz -L fuzz), ~20 s per target.
enable_testing()
set(PCL_SPNERF_FUZZ_SMOKE_SECONDS 20 CACHE STRING "Seconds per target of the fuzz ctest entries")
foreach(name ${PCL_SPNERF_FUZZ_TARGETS})
  add_test(NAME ${name}_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_all.sh ${PCL_SPNERF_FUZZ_SMOKE_SECONDS})
  set_tests_properties(${name}_smoke PROPERTIES LABELS fuzz TIMEOUT 300 ENVIRONMENT
    "ONLY=${name};NO_BUILD=1;JOBS=1;BUILD_DIR=${PROJECT_BINARY_DIR};WORK=${PROJECT_BINARY_DIR}/fuzz-smoke/${name};PCL_SPNERF_SHARED_DIR=${PCL_SPNERF_SHARED_DIR}")
endforeach()
