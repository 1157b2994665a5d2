# The pcl_spnerf library. Sources are collected per module folder (src/<module>/*.cpp) so that
# modules can be added without touching this file. Headers live in include/pcl/spnerf/.
file(GLOB_RECURSE PCL_SPNERF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB_RECURSE PCL_SPNERF_HEADERS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/*.h ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/*.hpp)

# Sources that include VTK (src/viz/*_vtk.cpp) build separately, see below.
set(PCL_SPNERF_VTK_SOURCES ${PCL_SPNERF_SOURCES})
list(FILTER PCL_SPNERF_VTK_SOURCES INCLUDE REGEX "/src/viz/[^/]*_vtk\\.cpp$")
list(FILTER PCL_SPNERF_SOURCES EXCLUDE REGEX "/src/viz/[^/]*_vtk\\.cpp$")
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
# where Eigen aligns fixed-size types to 16 bytes. Pin that alignment for the library and
# everything linking it, so that structs holding Eigen members (PCL point clouds, our Frame)
# have one layout in every translation unit.
target_compile_definitions(pcl_spnerf PUBLIC ${PCL_DEFINITIONS} EIGEN_MAX_ALIGN_BYTES=16)
# -march=native (PCL_SPNERF_NATIVE) reaches one file only: the float GEMM kernel, which uses a
# private, renamed copy of Eigen behind a raw-pointer interface (src/common/sgemm_kernel.h).
# Compiling the whole library with AVX would break the heap ABI: with AVX Eigen's
# EIGEN_DEFAULT_ALIGN_BYTES is 32/64 whatever the maximum, its aligned_malloc switches to a
# hand-made allocator whose blocks a plain-SSE2 translation unit (a user's program, Debian's
# PCL) frees with free() ("double free or corruption"), and forcing malloc instead breaks the
# GEMM's aligned packing stores.
# With OpenBLAS found the kernel calls cblas_sgemm instead (its own runtime CPU dispatch).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/common/sgemm_kernel.cpp PROPERTIES
  COMPILE_OPTIONS "${PCL_SPNERF_ARCH_FLAGS}")
if(OPENBLAS_FOUND)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/common/sgemm_kernel.cpp APPEND PROPERTY
    COMPILE_DEFINITIONS PCL_SPNERF_HAVE_OPENBLAS)
  target_link_libraries(pcl_spnerf PRIVATE PkgConfig::OPENBLAS)
  message(STATUS "pcl_spnerf: float GEMMs through OpenBLAS ${OPENBLAS_VERSION} (${OPENBLAS_LIBDIR})")
else()
  message(STATUS "pcl_spnerf: float GEMMs through Eigen (OpenBLAS not found or PCL_SPNERF_USE_OPENBLAS=OFF)")
endif()
target_link_libraries(pcl_spnerf
  PUBLIC ${PCL_LIBRARIES} Eigen3::Eigen OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE ZLIB::ZLIB PkgConfig::RE2 $<BUILD_INTERFACE:pcl_spnerf_warnings>)

# viz: the VTK renders (src/viz/*_vtk.cpp) are compiled in an object library of their own, so
# VTK's include paths and autoinit definitions reach only those files (the public header has
# no VTK, the other sources are not rebuilt or slowed down by VTK). Linking the object library
# privately adds its objects to libpcl_spnerf and links VTK without propagating it.
# vtk_module_autoinit registers the object-factory overrides (vtkRenderWindow -> X11/OpenGL2,
# FreeType text, context 2-D); without it VTK reports "no override found for vtkRenderWindow".
add_library(pcl_spnerf_viz_vtk OBJECT ${PCL_SPNERF_VTK_SOURCES})
target_include_directories(pcl_spnerf_viz_vtk PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(pcl_spnerf_viz_vtk PRIVATE EIGEN_MAX_ALIGN_BYTES=16)
target_link_libraries(pcl_spnerf_viz_vtk PRIVATE Eigen3::Eigen ${PCL_SPNERF_VTK_TARGETS}
  ${CMAKE_DL_LIBS} pcl_spnerf_warnings)
vtk_module_autoinit(TARGETS pcl_spnerf_viz_vtk MODULES ${PCL_SPNERF_VTK_TARGETS})
target_link_libraries(pcl_spnerf PRIVATE $<BUILD_INTERFACE:pcl_spnerf_viz_vtk>)
if(NOT BUILD_SHARED_LIBS)
  # a static libpcl_spnerf needs VTK at the consumer's link (pcl_spnerfConfig finds it)
  target_link_libraries(pcl_spnerf PRIVATE ${PCL_SPNERF_VTK_TARGETS} ${CMAKE_DL_LIBS})
endif()
set_target_properties(pcl_spnerf PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

install(TARGETS pcl_spnerf EXPORT pcl_spnerfTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# CLIP's BPE vocabulary (MIT, OpenAI CLIP), found by the tokenizer at its installed path, else
# in the source tree (or $PCL_SPNERF_CLIP_VOCAB).
install(FILES data/bpe_simple_vocab_16e6.txt.gz DESTINATION ${CMAKE_INSTALL_DATADIR}/pcl_spnerf)
# The source-tree copy is named by an absolute path (not __FILE__, which a compiler launcher such
# as ccache with CCACHE_BASEDIR makes relative).
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/clip/tokenizer.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  PCL_SPNERF_CLIP_VOCAB_PATH="${CMAKE_INSTALL_FULL_DATADIR}/pcl_spnerf/bpe_simple_vocab_16e6.txt.gz"
  PCL_SPNERF_CLIP_VOCAB_SOURCE_PATH="${CMAKE_CURRENT_SOURCE_DIR}/data/bpe_simple_vocab_16e6.txt.gz")

# Sanitizer builds (the asan preset, PCL_SPNERF_BUILD_FUZZERS): stb_image_write's JPEG encoder,
# compiled into src/io/image.cpp, left-shifts negative ints (undefined before C++20, what every
# compiler does is the intended two's-complement result). Third-party code: that one UBSan check
# is off for this file only.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined" OR PCL_SPNERF_BUILD_FUZZERS)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/io/image.cpp APPEND PROPERTY COMPILE_OPTIONS -fno-sanitize=shift-base)
endif()
