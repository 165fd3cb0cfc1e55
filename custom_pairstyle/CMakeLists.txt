cmake_minimum_required(VERSION 3.20)
project(flocplugin LANGUAGES CXX)

# Build the LAMMPS plugin against the installed PyPI wheel (headers + liblammps.so) and the
# MPI headers of its mpich wheel. See find_lammps.py for why LAMMPSConfig.cmake is not used.
find_package(Python COMPONENTS Interpreter REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/find_lammps.py"
  OUTPUT_VARIABLE _paths RESULT_VARIABLE _rc ERROR_VARIABLE _err
  OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "cannot locate the LAMMPS wheel: ${_err}")
endif()
string(REPLACE "\n" ";" _paths "${_paths}")
list(GET _paths 0 LAMMPS_INCLUDE_DIR)
list(GET _paths 1 MPI_INCLUDE_DIR)
list(GET _paths 2 LAMMPS_LIBRARY)
list(GET _paths 3 LAMMPS_VERSION_STRING)
message(STATUS "LAMMPS headers: ${LAMMPS_INCLUDE_DIR}")
message(STATUS "MPI headers:    ${MPI_INCLUDE_DIR}")
message(STATUS "LAMMPS version: ${LAMMPS_VERSION_STRING}")

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

add_library(flocplugin MODULE plugin.cpp pair_floc.cpp fix_floc_history.cpp
  fix_floc_resistance.cpp)
target_include_directories(flocplugin PRIVATE "${LAMMPS_INCLUDE_DIR}" "${MPI_INCLUDE_DIR}")
# The wheel uses the default integer sizes (LAMMPS_SMALLBIG: 32-bit tags, 64-bit bigint).
target_compile_definitions(flocplugin PRIVATE FLOC_LAMMPS_VERSION="${LAMMPS_VERSION_STRING}")
# -O3: the lubrication matvec and the pair loop run ~25% faster than at -O2 (measured with
# benchmarks/pair_floc_vs_granular.py); IEEE semantics are kept (no -ffast-math), so results
# are the same. -fopenmp-simd: the '#pragma omp simd' reductions of the resistance solve
# vectorise (no OpenMP runtime is used)
target_compile_options(flocplugin PRIVATE -O3 -fopenmp-simd -Wall -Wextra -Wno-unused-parameter)
# LAMMPS resolves the plugin's references into liblammps when it dlopen()s it; linking
# against the same soname (liblammps.so.0) makes that explicit and lets the dynamic loader
# reuse the copy that is already loaded.
target_link_libraries(flocplugin PRIVATE "${LAMMPS_LIBRARY}")
set_target_properties(flocplugin PROPERTIES PREFIX "" OUTPUT_NAME flocplugin SUFFIX ".so"
  INSTALL_RPATH "$ORIGIN/../lammps")
install(TARGETS flocplugin LIBRARY DESTINATION floc_plugin)

# pair floc for LIGGGHTS 3.8 (optional second engine): built only where LIGGGHTS' development
# headers and the OpenMPI headers it was compiled with are installed (Debian:
# `apt-get install liggghts libliggghts-dev libopenmpi-dev`). The same sources, compiled with
# -DFLOC_LIGGGHTS (floc_engine.h), plus the registration shim liggghts/floc_liggghts.cpp;
# coupler/particles/liggghts_instance.py loads it. FLOC_LIGGGHTS=OFF skips it.
option(FLOC_LIGGGHTS "build pair floc for LIGGGHTS when its headers are installed" ON)
find_path(LIGGGHTS_INCLUDE_DIR library.h PATHS /usr/include/liggghts NO_DEFAULT_PATH)
find_library(LIGGGHTS_LIBRARY liggghts)
find_path(OPENMPI_INCLUDE_DIR mpi.h NO_DEFAULT_PATH PATHS
  /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openmpi/include /usr/lib/x86_64-linux-gnu/openmpi/include
  /usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/openmpi /usr/include/openmpi)
if(FLOC_LIGGGHTS AND LIGGGHTS_INCLUDE_DIR AND LIGGGHTS_LIBRARY AND OPENMPI_INCLUDE_DIR)
  message(STATUS "LIGGGHTS headers: ${LIGGGHTS_INCLUDE_DIR} (building floc_liggghts.so)")
  add_library(floc_liggghts SHARED liggghts/floc_liggghts.cpp pair_floc.cpp
    fix_floc_history.cpp fix_floc_resistance.cpp)
  target_include_directories(floc_liggghts PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}"
    "${LIGGGHTS_INCLUDE_DIR}" "${OPENMPI_INCLUDE_DIR}")
  # OMPI_SKIP_MPICXX: LIGGGHTS uses MPI's C interface only (no libmpi_cxx at run time)
  target_compile_definitions(floc_liggghts PRIVATE FLOC_LIGGGHTS OMPI_SKIP_MPICXX=1)
  target_compile_options(floc_liggghts PRIVATE -O3 -fopenmp-simd -Wall -Wextra -Wno-unused-parameter)
  target_link_libraries(floc_liggghts PRIVATE "${LIGGGHTS_LIBRARY}")
  set_target_properties(floc_liggghts PROPERTIES PREFIX "" SUFFIX ".so")
  install(TARGETS floc_liggghts LIBRARY DESTINATION floc_plugin)
  # the launcher for input decks (liggghts/liggghts_floc_main.cpp), installed beside the
  # environment's other commands; it finds floc_liggghts.so in the installed package
  add_executable(lmp_liggghts_floc liggghts/liggghts_floc_main.cpp)
  target_include_directories(lmp_liggghts_floc PRIVATE "${LIGGGHTS_INCLUDE_DIR}" "${OPENMPI_INCLUDE_DIR}")
  target_compile_definitions(lmp_liggghts_floc PRIVATE OMPI_SKIP_MPICXX=1)
  find_library(OPENMPI_LIBRARY NAMES mpi PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openmpi/lib
    /usr/lib/x86_64-linux-gnu/openmpi/lib NO_DEFAULT_PATH)
  target_link_libraries(lmp_liggghts_floc PRIVATE floc_liggghts "${LIGGGHTS_LIBRARY}" "${OPENMPI_LIBRARY}")
  set(_site "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages")
  set_target_properties(lmp_liggghts_floc PROPERTIES
    INSTALL_RPATH "$ORIGIN/../${_site}/floc_plugin" BUILD_RPATH "$<TARGET_FILE_DIR:floc_liggghts>")
  if(DEFINED SKBUILD_SCRIPTS_DIR)
    install(TARGETS lmp_liggghts_floc RUNTIME DESTINATION "${SKBUILD_SCRIPTS_DIR}")
  endif()
else()
  message(STATUS "LIGGGHTS headers not found: pair floc is built for LAMMPS only")
endif()

# FLOC_NATIVE=ON compiles for the build machine's CPU (-march=native: AVX2/AVX-512, FMA):
# 7-10% less wall time per coupled Flo9 step (docs/pair_floc.md, "Cost"). Results then
# differ at round-off (fused multiply-adds, wider simd reductions), and the plugin runs
# only on CPUs with the build machine's instruction set, so it is off by default. Both
# engines' builds get it, so that they stay bit-identical to each other.
option(FLOC_NATIVE "compile the plugin for the build machine's CPU (-march=native)" OFF)
if(FLOC_NATIVE)
  target_compile_options(flocplugin PRIVATE -march=native)
  if(TARGET floc_liggghts)
    target_compile_options(floc_liggghts PRIVATE -march=native)
  endif()
endif()
