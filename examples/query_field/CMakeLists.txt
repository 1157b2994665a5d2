# Standalone build against an installed pcl_spnerf:
#   cmake -S examples/query_field -B build-example -DCMAKE_PREFIX_PATH=/path/to/install
cmake_minimum_required(VERSION 3.16)
project(pcl_spnerf_example_query_field CXX)
set(CMAKE_CXX_STANDARD 17)
# only the modules this program uses (each brings the modules it links)
find_package(pcl_spnerf REQUIRED COMPONENTS language merging pipeline io)
add_executable(query_field main.cpp)
target_link_libraries(query_field PRIVATE pcl_spnerf::language pcl_spnerf::merging pcl_spnerf::pipeline pcl_spnerf::io)
