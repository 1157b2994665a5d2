# The examples are small standalone CMake projects that use find_package(pcl_spnerf); the test
# suite builds them against an installed tree (tests/apps/test_install_and_examples.sh).
# Here they are also built in-tree, so a broken example breaks the normal build (against the
# everything target; the install test builds them with their own component lists; pcl_io for
# superpoints_ply's PCL PLY reader).
file(GLOB PCL_SPNERF_EXAMPLE_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${PCL_SPNERF_EXAMPLE_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/main.cpp)
    get_filename_component(name ${dir} NAME)
    add_executable(example_${name} ${dir}/main.cpp)
    target_link_libraries(example_${name} PRIVATE pcl_spnerf::pcl_spnerf pcl_io)
  endif()
endforeach()
