# Finds PCL on Debian 12: the components in PCL_SPNERF_PCL_COMPONENTS (default: those the
# build of pcl_spnerf needs; the package config sets the ones of the requested components).
# Only PCL's io component brings VTK (pcl_io's optional dependency): then, and only then,
# MPI is found first. Debian's VTK 9.1 config references the imported target VTK::mpi; it only
# exists when MPI has been found first, otherwise find_package(PCL) fails with
# "The link interface of target VTK::mpi contains: MPI::MPI_C but the target was not found".
# Finding MPI's C component first (libopenmpi-dev) defines MPI::MPI_C. FindMPI's C component
# needs the C language, which a C++-only consumer project has not enabled.
if(NOT PCL_SPNERF_PCL_COMPONENTS)
  set(PCL_SPNERF_PCL_COMPONENTS common io search kdtree octree features segmentation sample_consensus)
endif()
if("io" IN_LIST PCL_SPNERF_PCL_COMPONENTS AND NOT TARGET MPI::MPI_C)
  get_property(_spnerf_langs GLOBAL PROPERTY ENABLED_LANGUAGES)
  if(NOT "C" IN_LIST _spnerf_langs)
    enable_language(C)
  endif()
  find_package(MPI QUIET COMPONENTS C)
endif()
find_package(PCL 1.10 REQUIRED COMPONENTS ${PCL_SPNERF_PCL_COMPONENTS})
