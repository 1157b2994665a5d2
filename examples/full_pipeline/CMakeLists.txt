# Standalone build against an installed pcl_spnerf:
#   cmake -S examples/full_pipeline -B build-example -DCMAKE_PREFIX_PATH=/path/to/install
cmake_minimum_required(VERSION 3.16)
project(pcl_spnerf_example_full_pipeline CXX)
set(CMAKE_CXX_STANDARD 17)
# only the modules this program uses (each brings the modules it links)
find_package(pcl_spnerf REQUIRED COMPONENTS superpoints simulation language merging eval pipeline io io_pcd)
add_executable(full_pipeline main.cpp)
target_link_libraries(full_pipeline PRIVATE pcl_spnerf::superpoints pcl_spnerf::simulation pcl_spnerf::language
  pcl_spnerf::merging pcl_spnerf::eval pcl_spnerf::pipeline pcl_spnerf::io pcl_spnerf::io_pcd)
