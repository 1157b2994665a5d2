# Standalone build against an installed pcl_spnerf:
#   cmake -S examples/load_scene -B build-example -DCMAKE_PREFIX_PATH=/path/to/install
cmake_minimum_required(VERSION 3.16)
project(pcl_spnerf_example_load_scene CXX)
set(CMAKE_CXX_STANDARD 17)
# only the modules this program uses (each brings the modules it links)
find_package(pcl_spnerf REQUIRED COMPONENTS io)
add_executable(load_scene main.cpp)
target_link_libraries(load_scene PRIVATE pcl_spnerf::io)
