# Warnings on, no fast-math. GCC contracts a*b+c into FMA by default even with -std=c++17; the
# superpoint port (bit-exact float32) disables it per file with #pragma GCC optimize("fp-contract=off").
add_library(pcl_spnerf_warnings INTERFACE)
target_compile_options(pcl_spnerf_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wno-unused-parameter>
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
set(PCL_SPNERF_ARCH_FLAGS "")
if(PCL_SPNERF_NATIVE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(PCL_SPNERF_ARCH_FLAGS -march=native)
endif()
