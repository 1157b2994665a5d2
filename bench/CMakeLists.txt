# Google Benchmark targets: one executable per bench/bench_*.cpp (not run by ctest).
file(GLOB PCL_SPNERF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${PCL_SPNERF_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pcl_spnerf::pcl_spnerf benchmark::benchmark pcl_spnerf_warnings)
  target_compile_definitions(${name} PRIVATE PCL_SPNERF_SHARED_DIR="${PCL_SPNERF_SHARED_DIR}")
endforeach()
