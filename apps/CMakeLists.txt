# One executable per apps/pcl_spnerf_*.cpp. Shared CLI helpers live in apps/common/.
file(GLOB PCL_SPNERF_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pcl_spnerf_*.cpp)
file(GLOB PCL_SPNERF_APP_COMMON CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
add_library(pcl_spnerf_app_common STATIC ${PCL_SPNERF_APP_COMMON})
target_include_directories(pcl_spnerf_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# (app_main.cpp sets the OpenMP thread count of --threads)
target_link_libraries(pcl_spnerf_app_common PUBLIC pcl_spnerf::common OpenMP::OpenMP_CXX PRIVATE pcl_spnerf_warnings)
# The run options generated from pipeline::RunSpec's tables (pcl_spnerf_segment): a library of
# their own, so that the apps that do not run the pipeline do not link it.
add_library(pcl_spnerf_app_spec STATIC ${CMAKE_CURRENT_SOURCE_DIR}/spec/spec_options.cpp)
target_include_directories(pcl_spnerf_app_spec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pcl_spnerf_app_spec PUBLIC pcl_spnerf::pipeline PRIVATE pcl_spnerf_warnings)

# pcl_spnerf_batch's runner (manifests, scene runs, Slurm scripts, the dataset report): an
# app-private library (tests/test_batch.cpp links it too), not part of the installed package.
file(GLOB PCL_SPNERF_BATCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/batch/*.cpp)
add_library(pcl_spnerf_batch_runner STATIC ${PCL_SPNERF_BATCH_SOURCES})
target_include_directories(pcl_spnerf_batch_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pcl_spnerf_batch_runner PUBLIC pcl_spnerf::pipeline
  PRIVATE pcl_spnerf::eval pcl_spnerf::viz pcl_spnerf::io pcl_spnerf_warnings)

# The modules each app links (only those: pcl_spnerf_superpoints --help starts without VTK,
# RE2, OpenBLAS or the CLIP code; README "Start-up and linking").
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_batch      pipeline)
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_clip       clip io)
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_eval       eval)
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_info       io)
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_query      pipeline merging superpoints clip viz io)
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_segment    pipeline)
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_superpoints superpoints io)
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_train      language field io_pcd io)
set(PCL_SPNERF_APP_MODULES_pcl_spnerf_view       pipeline viz io)
foreach(src ${PCL_SPNERF_APP_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  if(NOT DEFINED PCL_SPNERF_APP_MODULES_${name})
    message(FATAL_ERROR "apps/CMakeLists.txt: list the modules ${name} links (PCL_SPNERF_APP_MODULES_${name})")
  endif()
  list(TRANSFORM PCL_SPNERF_APP_MODULES_${name} PREPEND pcl_spnerf:: OUTPUT_VARIABLE _modules)
  target_link_libraries(${name} PRIVATE ${_modules} pcl_spnerf_app_common pcl_spnerf_warnings)
  if(name STREQUAL "pcl_spnerf_batch")
    target_link_libraries(${name} PRIVATE pcl_spnerf_batch_runner)
  elseif(name STREQUAL "pcl_spnerf_segment")
    target_link_libraries(${name} PRIVATE pcl_spnerf_app_spec)
  endif()
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()

# pcl_spnerf_view also needs PCLVisualizer. The library's find_package(PCL) does not ask for
# the visualization component: that would put pcl_visualization and every VTK module PCL knows
# (Qt included) into PCL_LIBRARIES, i.e. into the link of every target and of the installed
# package. A second find_package(PCL) would redefine PCL's imported targets, so the library
# is found directly here (it sits beside the other PCL libraries; its headers are in
# PCL_INCLUDE_DIRS).
if(TARGET pcl_spnerf_view)
  find_library(PCL_SPNERF_PCL_VISUALIZATION_LIBRARY NAMES pcl_visualization
               HINTS ${PCL_LIBRARY_DIRS} REQUIRED)
  find_package(VTK 9 REQUIRED COMPONENTS RenderingLOD InteractionWidgets)
  # pcl_visualization's own PCL dependencies: common io kdtree search octree (pcl_io, octree,
  # kdtree come with pcl_search / pcl_io)
  target_include_directories(pcl_spnerf_view SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(pcl_spnerf_view PRIVATE ${PCL_SPNERF_PCL_VISUALIZATION_LIBRARY}
    pcl_common pcl_io pcl_search ${PCL_SPNERF_VTK_TARGETS} VTK::RenderingLOD VTK::InteractionWidgets)
  vtk_module_autoinit(TARGETS pcl_spnerf_view MODULES ${PCL_SPNERF_VTK_TARGETS}
                      VTK::RenderingLOD VTK::InteractionWidgets)
endif()
