# Finds PCL (and with it VTK) on Debian 12.
# Debian's VTK 9.1 config references the imported target VTK::mpi; it only exists when
# MPI has been found first, otherwise find_package(PCL) fails with
# "The link interface of target VTK::IOParallel contains VTK::mpi". Finding MPI's C
# component first (libopenmpi-dev) defines MPI::MPI_C and lets VTK create VTK::mpi.
if(NOT TARGET MPI::MPI_C)
  find_package(MPI QUIET COMPONENTS C)
endif()
find_package(PCL 1.10 REQUIRED COMPONENTS common io search kdtree features segmentation sample_consensus)
