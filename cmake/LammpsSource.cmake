# Imported target demshell::lammps for a LAMMPS built from source, with any MPI.
#   LAMMPS_DIR         install prefix or build tree providing LAMMPSConfig.cmake, or
#   LAMMPS_SOURCE_DIR  the src/ folder of a LAMMPS checkout (headers only; the symbols
#                      come from the lmp binary that loads the plugin).
set(LAMMPS_SOURCE_DIR "" CACHE PATH "LAMMPS source folder (the src/ of a checkout)")
find_package(MPI REQUIRED COMPONENTS CXX)

add_library(demshell::lammps INTERFACE IMPORTED)
if(LAMMPS_SOURCE_DIR)
  if(NOT EXISTS ${LAMMPS_SOURCE_DIR}/bond.h)
    message(FATAL_ERROR "LAMMPS_SOURCE_DIR='${LAMMPS_SOURCE_DIR}' has no bond.h: point it at the src/ folder")
  endif()
  target_include_directories(demshell::lammps INTERFACE ${LAMMPS_SOURCE_DIR})
  target_link_libraries(demshell::lammps INTERFACE MPI::MPI_CXX)
else()
  find_package(LAMMPS REQUIRED CONFIG)
  target_link_libraries(demshell::lammps INTERFACE LAMMPS::lammps MPI::MPI_CXX)
endif()
