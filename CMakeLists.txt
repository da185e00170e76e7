cmake_minimum_required(VERSION 3.20)
# C is enabled because CMake's FindHDF5 needs it for the C API.
project(grainflow VERSION 0.1.0 DESCRIPTION "Header-only CFD-DEM for fluidized beds" LANGUAGES C CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(GRAINFLOW_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(GRAINFLOW_TOP_LEVEL ON)
endif()
option(GRAINFLOW_BUILD_TESTS "Build the Catch2 test suite" ${GRAINFLOW_TOP_LEVEL})
option(GRAINFLOW_BUILD_EXAMPLES "Build the example programs" ${GRAINFLOW_TOP_LEVEL})
option(GRAINFLOW_BUILD_BENCH "Build the benchmarks" ${GRAINFLOW_TOP_LEVEL})
option(GRAINFLOW_NATIVE "Compile grainflow's own programs for this machine's processor (-march=native)" ON)
option(GRAINFLOW_SANITIZE "Build tests and examples with -fsanitize=address,undefined" OFF)
option(GRAINFLOW_MPI "The MPI domain decomposition (<grainflow/parallel/...>, target grainflow::mpi) and its tests; needs MPI (Debian: libopenmpi-dev)" OFF)
set(GRAINFLOW_PROGRAM_MODELS "all" CACHE STRING
  "Models water_bed and air_bed are built with: all (every contact and rolling law, closure, scheme and pressure solver) or study (the study's model with every void-fraction scheme: a shorter build, as for the sanitizer tests)")
set_property(CACHE GRAINFLOW_PROGRAM_MODELS PROPERTY STRINGS all study)
if(NOT GRAINFLOW_PROGRAM_MODELS MATCHES "^(all|study)$")
  message(FATAL_ERROR "GRAINFLOW_PROGRAM_MODELS is '${GRAINFLOW_PROGRAM_MODELS}': give all or study")
endif()

if(GRAINFLOW_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.10 REQUIRED CONFIG)
find_package(tomlplusplus 3 REQUIRED CONFIG)

# The library: headers only.
add_library(grainflow INTERFACE)
add_library(grainflow::grainflow ALIAS grainflow)
target_include_directories(grainflow INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(grainflow INTERFACE cxx_std_20)
target_link_libraries(grainflow INTERFACE Eigen3::Eigen fmt::fmt OpenMP::OpenMP_CXX)
# Square roots in the contact loops vectorize only when sqrt need not set errno; grainflow never
# reads errno after a math call.
target_compile_options(grainflow INTERFACE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fno-math-errno>)

# HDF5 output, checkpoints and XDMF: its own target so the core does not pay for HDF5.
add_library(grainflow_io INTERFACE)
add_library(grainflow::io ALIAS grainflow_io)
set_target_properties(grainflow_io PROPERTIES EXPORT_NAME io)
target_link_libraries(grainflow_io INTERFACE grainflow hdf5::hdf5)

# The MPI decomposition (<grainflow/parallel/communicator.hpp>, distributed_dem.hpp): a target of its
# own, so that the library needs no MPI unless asked for it.
if(GRAINFLOW_MPI)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(FATAL_ERROR "GRAINFLOW_MPI=ON, but no MPI was found for C++: install Debian's Open MPI "
      "(apt-get install -y libopenmpi-dev openmpi-bin), or configure with -DGRAINFLOW_MPI=OFF")
  endif()
  add_library(grainflow_mpi INTERFACE)
  add_library(grainflow::mpi ALIAS grainflow_mpi)
  set_target_properties(grainflow_mpi PROPERTIES EXPORT_NAME mpi)
  target_link_libraries(grainflow_mpi INTERFACE grainflow MPI::MPI_CXX)
  target_compile_definitions(grainflow_mpi INTERFACE GRAINFLOW_WITH_MPI=1)
endif()

# Program support (<grainflow/app.hpp>: CLI options, case files through toml++, summary.json through
# nlohmann-json): not the library, a target of its own for programs built on it. Debian's toml++ is
# a compiled library (its target defines TOML_HEADER_ONLY=0): its parser is not rebuilt per program.
add_library(grainflow_app INTERFACE)
add_library(grainflow::app ALIAS grainflow_app)
set_target_properties(grainflow_app PROPERTIES EXPORT_NAME app)
target_link_libraries(grainflow_app INTERFACE grainflow nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)

set(_grainflow_targets grainflow grainflow_io grainflow_app)
if(GRAINFLOW_MPI)
  list(APPEND _grainflow_targets grainflow_mpi)
endif()
install(TARGETS ${_grainflow_targets} EXPORT grainflowTargets)
install(DIRECTORY include/grainflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT grainflowTargets NAMESPACE grainflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grainflow)
configure_package_config_file(cmake/grainflowConfig.cmake.in
  ${PROJECT_BINARY_DIR}/grainflowConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grainflow)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/grainflowConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/grainflowConfig.cmake ${PROJECT_BINARY_DIR}/grainflowConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grainflow)

# Warnings and sanitizers for grainflow's own programs (not exported to users).
add_library(grainflow_dev_flags INTERFACE)
target_compile_options(grainflow_dev_flags INTERFACE -Wall -Wextra -Wpedantic)
if(GRAINFLOW_NATIVE)
  target_compile_options(grainflow_dev_flags INTERFACE -march=native)
endif()
if(GRAINFLOW_SANITIZE)
  # -O1 keeps the physics tests' run time within the CI budget; the checks are the same. -g1 (line
  # tables only; it follows the build type's -g, so it wins) keeps the file and line in every
  # sanitizer report and compiles in about 0.6 of -g's time (test_restart.cpp: 46 s against 77 s).
  target_compile_options(grainflow_dev_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined -O1 -g1)
  target_link_options(grainflow_dev_flags INTERFACE -fsanitize=address,undefined)
endif()

if(GRAINFLOW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRAINFLOW_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(GRAINFLOW_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# The coupling tests run water_bed and air_bed as subprocesses (bad input, restart, health stop).
if(GRAINFLOW_BUILD_TESTS AND GRAINFLOW_BUILD_EXAMPLES)
  add_dependencies(test_coupling water_bed air_bed)
endif()
