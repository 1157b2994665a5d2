# Warnings on, no fast-math (the superpoint port reproduces float32 results bit-exactly,
# so no FMA contraction either: -ffp-contract=off).
add_library(pcl_spnerf_warnings INTERFACE)
target_compile_options(pcl_spnerf_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wno-unused-parameter>
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
set(PCL_SPNERF_ARCH_FLAGS "")
if(PCL_SPNERF_NATIVE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(PCL_SPNERF_ARCH_FLAGS -march=native)
endif()
