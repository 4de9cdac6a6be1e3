# Imported target demshell::lammps for the PyPI wheel `lammps` and the PyPI `mpich`.
# The wheel ships public headers in <pkg>/include/lammps and liblammps.so in <pkg>/;
# mpich installs mpi.h in <prefix>/include and libmpi.so in <prefix>/lib.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(LAMMPS_WHEEL_DIR "" CACHE PATH "Directory of the installed lammps Python package (found if empty)")
set(MPICH_PREFIX "" CACHE PATH "Prefix of the PyPI mpich install (found if empty)")

if(NOT LAMMPS_WHEEL_DIR)
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c
      "import importlib.util as u; s = u.find_spec('lammps'); print(s.submodule_search_locations[0])"
    OUTPUT_VARIABLE LAMMPS_WHEEL_DIR OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0 OR NOT LAMMPS_WHEEL_DIR)
    message(FATAL_ERROR "The lammps wheel is not installed for ${Python3_EXECUTABLE}: "
                        "pip install lammps==2025.7.22.4.0, or set LAMMPS_WHEEL_DIR")
  endif()
endif()
if(NOT MPICH_PREFIX)
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c
      "import importlib.metadata as m, pathlib; f = [p for p in m.files('mpich') if p.name == 'mpi.h'][0]; print(pathlib.Path(f.locate()).resolve().parent.parent)"
    OUTPUT_VARIABLE MPICH_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0 OR NOT MPICH_PREFIX)
    message(FATAL_ERROR "The mpich wheel is not installed for ${Python3_EXECUTABLE}: "
                        "pip install mpich, or set MPICH_PREFIX")
  endif()
endif()

find_library(LAMMPS_WHEEL_LIB NAMES liblammps.so.0 lammps PATHS ${LAMMPS_WHEEL_DIR} NO_DEFAULT_PATH REQUIRED)
find_library(MPICH_LIB NAMES mpi PATHS ${MPICH_PREFIX}/lib NO_DEFAULT_PATH REQUIRED)
if(NOT EXISTS ${LAMMPS_WHEEL_DIR}/include/lammps/bond.h)
  message(FATAL_ERROR "No LAMMPS headers in ${LAMMPS_WHEEL_DIR}/include/lammps")
endif()
message(STATUS "LAMMPS wheel: ${LAMMPS_WHEEL_DIR}; MPICH: ${MPICH_PREFIX}")

add_library(demshell::lammps INTERFACE IMPORTED)
target_include_directories(demshell::lammps INTERFACE
  ${LAMMPS_WHEEL_DIR}/include/lammps ${MPICH_PREFIX}/include)
# The plugin resolves LAMMPS and MPI symbols from the process that loads it; linking
# them keeps the dependency explicit without an RPATH into one venv.
target_link_libraries(demshell::lammps INTERFACE ${LAMMPS_WHEEL_LIB} ${MPICH_LIB})
