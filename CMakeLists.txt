# demshell: bonded-DEM shell styles for LAMMPS, built as a plugin (demshellplugin.so).
#
# Two ways to find LAMMPS:
#   DEMSHELL_LAMMPS=wheel  (default) headers and liblammps.so of the PyPI wheel
#                          `lammps` in the Python environment, with the MPICH of the
#                          PyPI package `mpich`; the wheel's own CMake config is broken,
#                          so an imported target is made here (cmake/LammpsWheel.cmake).
#   DEMSHELL_LAMMPS=source a LAMMPS source tree or install built with any MPI (e.g. Open MPI
#                          on a cluster): set LAMMPS_SOURCE_DIR (the tree's src/) or
#                          LAMMPS_DIR (install prefix with lib/cmake/LAMMPS), and the MPI
#                          is found with FindMPI (MPI_CXX_COMPILER / MPI_HOME to choose one).
cmake_minimum_required(VERSION 3.20)
project(demshell VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(DEMSHELL_LAMMPS "wheel" CACHE STRING "Where LAMMPS comes from: wheel or source")
set_property(CACHE DEMSHELL_LAMMPS PROPERTY STRINGS wheel source)
set(DEMSHELL_LAMMPS_VERSION "22 Jul 2025" CACHE STRING
    "LAMMPS version string recorded in the plugin info (must match the LAMMPS it is loaded into)")
# the wheel build is made where it runs (make install); a cluster build may be made on a
# login node for other compute nodes, so there it is opt-in
if(DEMSHELL_LAMMPS STREQUAL "wheel")
  set(DEMSHELL_NATIVE_DEFAULT ON)
else()
  set(DEMSHELL_NATIVE_DEFAULT OFF)
endif()
option(DEMSHELL_NATIVE "Optimise for the build machine (-march=native)" ${DEMSHELL_NATIVE_DEFAULT})

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
if(DEMSHELL_LAMMPS STREQUAL "wheel")
  include(LammpsWheel)
elseif(DEMSHELL_LAMMPS STREQUAL "source")
  include(LammpsSource)
else()
  message(FATAL_ERROR "DEMSHELL_LAMMPS='${DEMSHELL_LAMMPS}': expected 'wheel' or 'source'")
endif()

add_library(demshellplugin MODULE
  src/demshell_plugin.cpp
  src/bond_dem_shell.cpp
  src/bond_dem_shell_evaluate.cpp
  src/bond_dem_shell_timestep.cpp
  src/bond_dem_shell_cells.cpp
  src/dem_shell_laws.cpp
  src/dem_shell_first_pass.cpp
  src/dem_shell_poisson_schedule.cpp
  src/dem_shell_fracture.cpp
  src/dem_shell_timestep.cpp
  src/dem_shell_stiffness.cpp
  src/fix_dem_shell_timestep.cpp
  src/fix_dem_shell_history.cpp
  src/fix_dem_shell_poisson.cpp
  src/fix_dem_shell_wall.cpp
  src/fix_nve_dem_shell.cpp
  src/pair_dem_shell_contact.cpp)
target_include_directories(demshellplugin PRIVATE src)
target_link_libraries(demshellplugin PRIVATE demshell::lammps)
target_compile_definitions(demshellplugin PRIVATE
  DEMSHELL_LAMMPS_VERSION="${DEMSHELL_LAMMPS_VERSION}" LAMMPS_SMALLBIG)
target_compile_options(demshellplugin PRIVATE -Wall -Wextra -Wno-unused-parameter)
# errno is never read: without it the compiler may vectorise square roots (the Poisson
# coupling's blocks of bonds)
target_compile_options(demshellplugin PRIVATE -fno-math-errno)
# every expression rounds as written: no fused multiply-adds of the compiler's choosing,
# whose choice differs between a kernel's instantiations (with and without the energy and
# virial, which output steps switch on) and between CPUs
target_compile_options(demshellplugin PRIVATE -ffp-contract=off)
if(DEMSHELL_NATIVE)
  target_compile_options(demshellplugin PRIVATE -march=native)
endif()
# LAMMPS' plugin loader looks for files named *plugin.so
set_target_properties(demshellplugin PROPERTIES PREFIX "" SUFFIX ".so")

if(SKBUILD)
  install(TARGETS demshellplugin LIBRARY DESTINATION demshell/plugins)
else()
  install(TARGETS demshellplugin LIBRARY DESTINATION lib/demshell)
endif()
