# Standalone build against an installed pcl_spnerf:
#   cmake -S examples/superpoints_ply -B build-example -DCMAKE_PREFIX_PATH=/path/to/install
cmake_minimum_required(VERSION 3.16)
project(pcl_spnerf_example_superpoints_ply CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_spnerf REQUIRED)
add_executable(superpoints_ply main.cpp)
target_link_libraries(superpoints_ply PRIVATE pcl_spnerf::pcl_spnerf)
