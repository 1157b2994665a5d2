include(PclSpnerfFindPCL)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(RE2 REQUIRED IMPORTED_TARGET re2)
# OpenBLAS behind the float GEMM kernel (src/kernels/sgemm_kernel.cpp); without it the kernel
# falls back to a private Eigen build (PCL_SPNERF_NATIVE decides its instruction set).
option(PCL_SPNERF_USE_OPENBLAS "Use OpenBLAS (if found) for the float GEMMs" ON)
if(PCL_SPNERF_USE_OPENBLAS)
  pkg_check_modules(OPENBLAS IMPORTED_TARGET openblas)
endif()
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
# VTK (already a dependency of Debian's PCL) for the offscreen pictures of pcl::spnerf::viz
# (linked privately into the library) and PCLVisualizer in pcl_spnerf_view. PclSpnerfFindPCL has
# found MPI first, so VTK::mpi resolves.
set(PCL_SPNERF_VTK_COMPONENTS CommonCore CommonDataModel CommonExecutionModel RenderingCore
    RenderingOpenGL2 RenderingAnnotation RenderingFreeType RenderingContext2D
    RenderingContextOpenGL2 ChartsCore ViewsContext2D InteractionStyle IOImage)
find_package(VTK 9 REQUIRED COMPONENTS ${PCL_SPNERF_VTK_COMPONENTS})
set(PCL_SPNERF_VTK_TARGETS "")
foreach(_c ${PCL_SPNERF_VTK_COMPONENTS})
  list(APPEND PCL_SPNERF_VTK_TARGETS VTK::${_c})
endforeach()
if(PCL_SPNERF_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PCL_SPNERF_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(NOT benchmark_FOUND)
    message(STATUS "Google Benchmark not found: benchmarks disabled")
    set(PCL_SPNERF_BUILD_BENCHMARKS OFF)
  endif()
endif()
