# Finds PCL (and with it VTK) on Debian 12.
# Debian's VTK 9.1 config references the imported target VTK::mpi; it only exists when
# MPI has been found first, otherwise find_package(PCL) fails with
# "The link interface of target VTK::mpi contains: MPI::MPI_C but the target was not found".
# Finding MPI's C component first (libopenmpi-dev) defines MPI::MPI_C. FindMPI's C component
# needs the C language, which a C++-only consumer project has not enabled.
if(NOT TARGET MPI::MPI_C)
  get_property(_spnerf_langs GLOBAL PROPERTY ENABLED_LANGUAGES)
  if(NOT "C" IN_LIST _spnerf_langs)
    enable_language(C)
  endif()
  find_package(MPI QUIET COMPONENTS C)
endif()
find_package(PCL 1.10 REQUIRED COMPONENTS common io search kdtree features segmentation sample_consensus)
