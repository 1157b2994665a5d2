# The pcl_spnerf library. Sources are collected per module folder (src/<module>/*.cpp) so that
# modules can be added without touching this file. Headers live in include/pcl/spnerf/.
file(GLOB_RECURSE PCL_SPNERF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB_RECURSE PCL_SPNERF_HEADERS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/*.h ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/*.hpp)

add_library(pcl_spnerf ${PCL_SPNERF_SOURCES} ${PCL_SPNERF_HEADERS})
# The superpoint port reproduces ScanNet's Segmentator bit-exactly in float32: no FMA
# contraction there (GCC contracts by default, even with -std=c++17).
file(GLOB PCL_SPNERF_EXACT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/superpoints/*.cpp)
set_source_files_properties(${PCL_SPNERF_EXACT_SOURCES} PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
add_library(pcl_spnerf::pcl_spnerf ALIAS pcl_spnerf)
target_include_directories(pcl_spnerf PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(pcl_spnerf SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_include_directories(pcl_spnerf SYSTEM PRIVATE ${STB_INCLUDE_DIR}
  ${CMAKE_CURRENT_SOURCE_DIR}/../third_party)
# Debian's PCL (and every library a user may link beside us) is built without -march=native,
# where Eigen aligns fixed-size types to 16 bytes. With AVX/AVX-512 enabled Eigen would align
# e.g. Matrix4f to 32/64 bytes and the layout of structs holding Eigen members (PCL point
# clouds, our Frame) would differ between translation units. Pin the alignment for the library
# and everything that links it, so -march=native stays an optimisation and not an ABI change.
target_compile_definitions(pcl_spnerf PUBLIC ${PCL_DEFINITIONS} EIGEN_MAX_ALIGN_BYTES=16)
target_link_libraries(pcl_spnerf
  PUBLIC ${PCL_LIBRARIES} Eigen3::Eigen OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE ZLIB::ZLIB PkgConfig::RE2 $<BUILD_INTERFACE:pcl_spnerf_warnings>)
target_compile_options(pcl_spnerf PRIVATE ${PCL_SPNERF_ARCH_FLAGS})
set_target_properties(pcl_spnerf PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

install(TARGETS pcl_spnerf EXPORT pcl_spnerfTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# CLIP's BPE vocabulary (MIT, OpenAI CLIP), found by the tokenizer at its installed path, else
# in the source tree (or $PCL_SPNERF_CLIP_VOCAB).
install(FILES data/bpe_simple_vocab_16e6.txt.gz DESTINATION ${CMAKE_INSTALL_DATADIR}/pcl_spnerf)
target_compile_definitions(pcl_spnerf PRIVATE
  PCL_SPNERF_CLIP_VOCAB_PATH="${CMAKE_INSTALL_FULL_DATADIR}/pcl_spnerf/bpe_simple_vocab_16e6.txt.gz")
