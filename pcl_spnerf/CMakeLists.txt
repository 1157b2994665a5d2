# The pcl_spnerf libraries: one per module folder, as PCL has them (pcl_common, pcl_io, ...).
# src/<module>/*.cpp is the library libpcl_spnerf_<module> (CMake target pcl_spnerf_lib_<module>,
# alias and installed component pcl_spnerf::<module>); the public headers are include/pcl/spnerf/<module>/*.h plus, for the
# PCL-style stages, include/pcl/spnerf/{supervoxel_graph_cut,language_field,
# language_field_estimator,affinity_merger}.h (modules superpoints, language, language, merging).
# pcl_spnerf::pcl_spnerf is an INTERFACE target linking every module.
#
# Each module links only what it uses; PUBLIC where its public headers need it, PRIVATE where
# only its sources do. The dependency graph (acyclic; -> = links) is the list
# PCL_SPNERF_MODULE_DEPS below, which the installed package config also reads (components).
# Measured with `nm -C -u` on the objects and the #include lines (doc/modules.md).
file(GLOB_RECURSE PCL_SPNERF_ALL_HEADERS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/*.h ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/*.hpp)

# pcl_spnerf_add_module(<name> [SOURCES f...] [PUBLIC deps...] [PRIVATE deps...] [HEADERS h...])
# Sources default to src/<name>/*.cpp, headers to include/pcl/spnerf/<name>/*.h (for IDEs).
# Module dependencies are named without prefix in MODULES (public) / PRIVATE_MODULES.
# The package (pcl_spnerfConfig.cmake's find_dependency) behind each link item: PCL:<component>,
# VTK, RE2, OPENBLAS, or the package name; build-only items and plain libraries give none.
function(pcl_spnerf_external_packages out)
  set(pkgs "")
  foreach(item ${ARGN})
    if(item MATCHES "^pcl_(.*)$")
      list(APPEND pkgs PCL:${CMAKE_MATCH_1})
    elseif(item MATCHES "^VTK::")
      list(APPEND pkgs VTK)
    elseif(item MATCHES "^PkgConfig::(.*)$")
      list(APPEND pkgs ${CMAKE_MATCH_1})
    elseif(item MATCHES "^([A-Za-z0-9_]+)::")
      list(APPEND pkgs ${CMAKE_MATCH_1})
    endif()
  endforeach()
  list(REMOVE_DUPLICATES pkgs)
  set(${out} ${pkgs} PARENT_SCOPE)
endfunction()

set(PCL_SPNERF_MODULES "")
set(PCL_SPNERF_MODULE_DEPS "")
function(pcl_spnerf_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;HEADERS;EXCLUDE_HEADERS;MODULES;PRIVATE_MODULES;PUBLIC;PRIVATE" ${ARGN})
  if(NOT M_SOURCES)
    file(GLOB M_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp)
  endif()
  file(GLOB _hdrs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/${name}/*.h
                                      ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.h)
  # target pcl_spnerf_lib_<name> (pcl_spnerf_clip, _eval, _superpoints are app names), file
  # libpcl_spnerf_<name>, alias and exported name pcl_spnerf::<name>
  set(tgt pcl_spnerf_lib_${name})
  add_library(${tgt} ${M_SOURCES} ${_hdrs} ${M_HEADERS})
  add_library(pcl_spnerf::${name} ALIAS ${tgt})
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME pcl_spnerf_${name}
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  target_include_directories(${tgt} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  # Debian's PCL (and every library a user may link beside us) is built without -march=native,
  # where Eigen aligns fixed-size types to 16 bytes. Pin that alignment for every module and
  # everything linking it, so that structs holding Eigen members (PCL point clouds, our Frame)
  # have one layout in every translation unit.
  target_compile_definitions(${tgt} PUBLIC EIGEN_MAX_ALIGN_BYTES=16)
  set(_pub "")
  foreach(m ${M_MODULES})
    list(APPEND _pub pcl_spnerf::${m})
  endforeach()
  set(_priv "")
  foreach(m ${M_PRIVATE_MODULES})
    list(APPEND _priv pcl_spnerf::${m})
  endforeach()
  target_link_libraries(${tgt} PUBLIC ${_pub} Eigen3::Eigen ${M_PUBLIC}
                               PRIVATE ${_priv} ${M_PRIVATE} $<BUILD_INTERFACE:pcl_spnerf_warnings>)
  install(TARGETS ${tgt} EXPORT pcl_spnerf_${name}Targets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(EXPORT pcl_spnerf_${name}Targets NAMESPACE pcl_spnerf::
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_spnerf)
  set(PCL_SPNERF_MODULES ${PCL_SPNERF_MODULES} ${name} PARENT_SCOPE)
  # For the header check (cmake/PclSpnerfHeaderCheck.cmake): the installed headers, the modules
  # and packages linked publicly.
  file(GLOB _public_hdrs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/${name}/*.h)
  if(M_EXCLUDE_HEADERS)
    list(REMOVE_ITEM _public_hdrs ${M_EXCLUDE_HEADERS})
  endif()
  set_property(GLOBAL PROPERTY PCL_SPNERF_HEADERS_${name} ${_public_hdrs} ${M_HEADERS})
  set_property(GLOBAL PROPERTY PCL_SPNERF_PUBLIC_MODULES_${name} ${M_MODULES})
  set_property(GLOBAL PROPERTY PCL_SPNERF_PUBLIC_PACKAGES_${name} ${M_PUBLIC})
  # For the package config's components: the modules it links (public and private) and the
  # external packages of its public / private links.
  pcl_spnerf_external_packages(_ext_pub ${M_PUBLIC})
  pcl_spnerf_external_packages(_ext_priv ${M_PRIVATE})
  set(PCL_SPNERF_MODULE_DEPS "${PCL_SPNERF_MODULE_DEPS}set(_pcl_spnerf_deps_${name} ${M_MODULES} ${M_PRIVATE_MODULES})
set(_pcl_spnerf_ext_${name} Eigen3 ${_ext_pub})
set(_pcl_spnerf_ext_private_${name} ${_ext_priv})\n" PARENT_SCOPE)
endfunction()

# ---- common: errors, atomic files, binary I/O, locks, resources (no PCL, no Eigen code)
pcl_spnerf_add_module(common PRIVATE ZLIB::ZLIB Threads::Threads)

# ---- kernels: the native-ISA float GEMM (private headers src/kernels/*.h, used by field and clip).
# -march=native (PCL_SPNERF_NATIVE) reaches this one file only: it uses a private, renamed copy
# of Eigen behind a raw-pointer interface (src/kernels/sgemm_kernel.h). Compiling the whole
# library with AVX would break the heap ABI: with AVX Eigen's EIGEN_DEFAULT_ALIGN_BYTES is 32/64
# whatever the maximum, its aligned_malloc switches to a hand-made allocator whose blocks a
# plain-SSE2 translation unit (a user's program, Debian's PCL) frees with free() ("double free
# or corruption"), and forcing malloc instead breaks the GEMM's aligned packing stores.
# With OpenBLAS found the kernel calls cblas_sgemm instead (its own runtime CPU dispatch).
set(_kernels_private "")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/kernels/sgemm_kernel.cpp PROPERTIES
  COMPILE_OPTIONS "${PCL_SPNERF_ARCH_FLAGS}")
if(OPENBLAS_FOUND)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/kernels/sgemm_kernel.cpp APPEND PROPERTY
    COMPILE_DEFINITIONS PCL_SPNERF_HAVE_OPENBLAS)
  set(_kernels_private PkgConfig::OPENBLAS)
  message(STATUS "pcl_spnerf: float GEMMs through OpenBLAS ${OPENBLAS_VERSION} (${OPENBLAS_LIBDIR})")
else()
  message(STATUS "pcl_spnerf: float GEMMs through Eigen (OpenBLAS not found or PCL_SPNERF_USE_OPENBLAS=OFF)")
endif()
pcl_spnerf_add_module(kernels PRIVATE ${_kernels_private} OpenMP::OpenMP_CXX)

# ---- io: images (stb), PLY, npy, cameras, datasets. No PCL library: PCL's
# PCD reader lives in libpcl_io, which on Debian needs 29 VTK libraries (and OpenNI, libusb,
# pcap), so io::readPointCloud (PLY or PCD) is the separate module io_pcd.
set(_io_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/io/point_cloud_io.cpp)
file(GLOB PCL_SPNERF_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp)
list(REMOVE_ITEM PCL_SPNERF_IO_SOURCES ${_io_sources})
# io/pcl_cloud.h (PlyMesh <-> pcl::PointCloud, header-only templates over PCL's types) belongs to
# io_pcd, which links PCL common publicly.
set(_pcl_cloud_h ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/io/pcl_cloud.h)
pcl_spnerf_add_module(io SOURCES ${PCL_SPNERF_IO_SOURCES} MODULES common EXCLUDE_HEADERS ${_pcl_cloud_h}
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB OpenMP::OpenMP_CXX)
target_include_directories(pcl_spnerf_lib_io SYSTEM PRIVATE ${STB_INCLUDE_DIR}
  ${CMAKE_CURRENT_SOURCE_DIR}/../third_party)
# Sanitizer builds (the asan preset, PCL_SPNERF_BUILD_FUZZERS): stb_image_write's JPEG encoder,
# compiled into src/io/image.cpp, left-shifts negative ints (undefined before C++20, what every
# compiler does is the intended two's-complement result). Third-party code: that one UBSan check
# is off for this file only.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined" OR PCL_SPNERF_BUILD_FUZZERS)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/io/image.cpp APPEND PROPERTY COMPILE_OPTIONS -fno-sanitize=shift-base)
endif()

# ---- io_pcd: io::readPointCloud (declared in io/ply.h): PLY through io, PCD through PCL's reader;
# io/pcl_cloud.h, the conversions to PCL's clouds.
pcl_spnerf_add_module(io_pcd SOURCES ${_io_sources} MODULES io common HEADERS ${_pcl_cloud_h}
  PUBLIC pcl_common PRIVATE pcl_io)

# ---- superpoints: SupervoxelGraphCut (ScanNet Segmentator port) and the cloud graph.
# The superpoint port reproduces ScanNet's Segmentator bit-exactly in float32: no FMA
# contraction there (GCC contracts by default, even with -std=c++17).
file(GLOB PCL_SPNERF_EXACT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/superpoints/*.cpp)
set_source_files_properties(${PCL_SPNERF_EXACT_SOURCES} PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
pcl_spnerf_add_module(superpoints MODULES common
  HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/supervoxel_graph_cut.h
          ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/impl/supervoxel_graph_cut.hpp
  PUBLIC pcl_common pcl_search PRIVATE OpenMP::OpenMP_CXX)

# ---- features: the FeatureExtractor interface and the on-disk feature cache.
pcl_spnerf_add_module(features MODULES io common PUBLIC nlohmann_json::nlohmann_json)

# ---- simulation: the built-in demo scene (procedural room, ray-cast views) and the simulated
# CLIP-like extractor, as PCL keeps its simulation module apart. No core module links it; the
# pipeline does (--demo, --features simulated), and the tests and benchmarks.
pcl_spnerf_add_module(simulation MODULES features io common PUBLIC nlohmann_json::nlohmann_json
  PRIVATE OpenMP::OpenMP_CXX)

# ---- clip: the CLIP ViT / text encoder, tokenizer (RE2), weights, dense features.
pcl_spnerf_add_module(clip MODULES features io common PRIVATE_MODULES kernels
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB PkgConfig::RE2 OpenMP::OpenMP_CXX)
# CLIP's BPE vocabulary (MIT, OpenAI CLIP), found by the tokenizer at its installed path, else
# in the source tree (or $PCL_SPNERF_CLIP_VOCAB).
install(FILES data/bpe_simple_vocab_16e6.txt.gz DESTINATION ${CMAKE_INSTALL_DATADIR}/pcl_spnerf)
# The source-tree copy is named by an absolute path (not __FILE__, which a compiler launcher such
# as ccache with CCACHE_BASEDIR makes relative).
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/clip/tokenizer.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  PCL_SPNERF_CLIP_VOCAB_PATH="${CMAKE_INSTALL_FULL_DATADIR}/pcl_spnerf/bpe_simple_vocab_16e6.txt.gz"
  PCL_SPNERF_CLIP_VOCAB_SOURCE_PATH="${CMAKE_CURRENT_SOURCE_DIR}/data/bpe_simple_vocab_16e6.txt.gz")

# ---- field: hash grid, MLPs, radiance field, volume rendering, trainer.
# field_common.h (public) calls OpenMP, hence PUBLIC.
pcl_spnerf_add_module(field MODULES io common PRIVATE_MODULES kernels
  PUBLIC nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)

# ---- language: LanguageField, LanguageFieldEstimator, the language trainer and losses.
# (language_field.h includes merging/relevancy.h and merging/superpoint_relevancy.h for two
# header-only type aliases, merging::EmbeddingMatrix / EmbedFunction: no link to merging.)
pcl_spnerf_add_module(language MODULES field features io common
  HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/language_field.h
          ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/language_field_estimator.h
          ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/impl/language_field_estimator.hpp
  PUBLIC pcl_common nlohmann_json::nlohmann_json)

# ---- merging: AffinityMerger, relevancy, affinity, the baselines.
pcl_spnerf_add_module(merging MODULES language features io common
  HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/affinity_merger.h
          ${CMAKE_CURRENT_SOURCE_DIR}/include/pcl/spnerf/impl/affinity_merger.hpp
  PUBLIC pcl_common PRIVATE OpenMP::OpenMP_CXX)

# ---- eval: metrics, label files.
pcl_spnerf_add_module(eval MODULES common PRIVATE_MODULES io PRIVATE nlohmann_json::nlohmann_json)

# ---- viz: offscreen VTK renders, image panels, the headless display.
# The VTK renders (src/viz/*_vtk.cpp) are compiled in an object library of their own, so VTK's
# include paths and autoinit definitions reach only those files (the public header has no VTK,
# the other sources are not rebuilt or slowed down by VTK). Linking the object library privately
# adds its objects to libpcl_spnerf_viz and links VTK without propagating it.
# vtk_module_autoinit registers the object-factory overrides (vtkRenderWindow -> X11/OpenGL2,
# FreeType text, context 2-D); without it VTK reports "no override found for vtkRenderWindow".
file(GLOB PCL_SPNERF_VIZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/viz/*.cpp)
set(PCL_SPNERF_VTK_SOURCES ${PCL_SPNERF_VIZ_SOURCES})
list(FILTER PCL_SPNERF_VTK_SOURCES INCLUDE REGEX "/src/viz/[^/]*_vtk\\.cpp$")
list(FILTER PCL_SPNERF_VIZ_SOURCES EXCLUDE REGEX "/src/viz/[^/]*_vtk\\.cpp$")
add_library(pcl_spnerf_viz_vtk OBJECT ${PCL_SPNERF_VTK_SOURCES})
target_include_directories(pcl_spnerf_viz_vtk PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(pcl_spnerf_viz_vtk PRIVATE EIGEN_MAX_ALIGN_BYTES=16)
target_link_libraries(pcl_spnerf_viz_vtk PRIVATE Eigen3::Eigen ${PCL_SPNERF_VTK_TARGETS}
  ${CMAKE_DL_LIBS} pcl_spnerf_warnings)
vtk_module_autoinit(TARGETS pcl_spnerf_viz_vtk MODULES ${PCL_SPNERF_VTK_TARGETS})
set(_viz_static_vtk "")
if(NOT BUILD_SHARED_LIBS)
  # a static libpcl_spnerf_viz needs VTK at the consumer's link (pcl_spnerfConfig finds it)
  set(_viz_static_vtk ${PCL_SPNERF_VTK_TARGETS} ${CMAKE_DL_LIBS})
endif()
# image_viz.cpp resizes panels with clip::resizeBicubic (the CLIP preprocessing's resampler).
pcl_spnerf_add_module(viz SOURCES ${PCL_SPNERF_VIZ_SOURCES} MODULES io common PRIVATE_MODULES clip
  PRIVATE $<BUILD_INTERFACE:pcl_spnerf_viz_vtk> ${_viz_static_vtk})

# ---- pipeline: the composition of the stages (pcl_spnerf_segment's job): the run
# specification, the methods, the stages, the run folder and its report. Its public headers hold
# the stages' configuration types (language, merging, simulation), hence those links are public.
pcl_spnerf_add_module(pipeline MODULES superpoints simulation language merging eval io common
  PRIVATE_MODULES io_pcd clip field viz
  PUBLIC nlohmann_json::nlohmann_json PRIVATE pcl_common)
# The demo preset (data/demo_preset.json) is data: compiled in as a string literal (so an
# installed binary needs no data file), installed beside the vocabulary for reference.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/demo_preset.json _demo_preset)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/demo_preset.inc.tmp "R\"PRESET(${_demo_preset})PRESET\"\n")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/generated/demo_preset.inc.tmp
               ${CMAKE_CURRENT_BINARY_DIR}/generated/demo_preset.inc COPYONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/demo_preset.json)
target_include_directories(pcl_spnerf_lib_pipeline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
install(FILES data/demo_preset.json DESTINATION ${CMAKE_INSTALL_DATADIR}/pcl_spnerf)

# ---- everything: pcl_spnerf::pcl_spnerf
add_library(pcl_spnerf INTERFACE)
add_library(pcl_spnerf::pcl_spnerf ALIAS pcl_spnerf)
foreach(m ${PCL_SPNERF_MODULES})
  target_link_libraries(pcl_spnerf INTERFACE pcl_spnerf::${m})
endforeach()
install(TARGETS pcl_spnerf EXPORT pcl_spnerfTargets)
install(EXPORT pcl_spnerfTargets NAMESPACE pcl_spnerf::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_spnerf)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# for the package config (CMakeLists.txt at the top configures cmake/pcl_spnerfConfig.cmake.in)
set(PCL_SPNERF_MODULES ${PCL_SPNERF_MODULES} PARENT_SCOPE)
set(PCL_SPNERF_MODULE_DEPS "${PCL_SPNERF_MODULE_DEPS}" PARENT_SCOPE)
