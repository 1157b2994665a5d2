# Standalone build against an installed pcl_spnerf:
#   cmake -S examples/full_pipeline -B build-example -DCMAKE_PREFIX_PATH=/path/to/install
cmake_minimum_required(VERSION 3.16)
project(pcl_spnerf_example_full_pipeline CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_spnerf REQUIRED)
add_executable(full_pipeline main.cpp)
target_link_libraries(full_pipeline PRIVATE pcl_spnerf::pcl_spnerf)
