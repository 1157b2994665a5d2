# Standalone build against an installed pcl_spnerf:
#   cmake -S examples/superpoints_ply -B build-example -DCMAKE_PREFIX_PATH=/path/to/install
cmake_minimum_required(VERSION 3.16)
project(pcl_spnerf_example_superpoints_ply CXX C)
set(CMAKE_CXX_STANDARD 17)
# SupervoxelGraphCut alone: no VTK, RE2, OpenBLAS or CLIP code comes with it.
find_package(pcl_spnerf REQUIRED COMPONENTS superpoints)
# The program reads its input with PCL's PLY reader (pcl_io). On Debian 12 PCL's io component
# brings VTK, whose config needs MPI::MPI_C found first (C language).
find_package(MPI QUIET COMPONENTS C)
find_package(PCL REQUIRED COMPONENTS io)
add_executable(superpoints_ply main.cpp)
target_link_libraries(superpoints_ply PRIVATE pcl_spnerf::superpoints pcl_io)
