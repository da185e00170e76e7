# The shared implementation of the fluidized-bed programs, compiled once.
# GRAINFLOW_PROGRAM_MODELS=study leaves out every model but the study's (with each void-fraction
# scheme): the other laws, closures and the other pressure solver are refused at run time, by name.
set(_bed_sources common/fluidized_bed.cpp common/fluidized_bed_options.cpp)
if(GRAINFLOW_PROGRAM_MODELS STREQUAL "all")
  list(APPEND _bed_sources common/fluidized_bed_models.cpp common/fluidized_bed_eigen_cg.cpp)
endif()
add_library(grainflow_bed_program STATIC ${_bed_sources})
if(GRAINFLOW_PROGRAM_MODELS STREQUAL "study")
  target_compile_definitions(grainflow_bed_program PUBLIC GRAINFLOW_PROGRAM_STUDY_MODELS_ONLY=1)
endif()
target_link_libraries(grainflow_bed_program PUBLIC grainflow::io grainflow::app grainflow_dev_flags)
target_include_directories(grainflow_bed_program PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# Every examples/*.cpp is a program of the same name.
file(GLOB _programs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT GRAINFLOW_MPI)
  list(FILTER _programs EXCLUDE REGEX "_mpi\\.cpp$")  # the MPI programs need -DGRAINFLOW_MPI=ON
endif()
foreach(src IN LISTS _programs)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE grainflow::io grainflow::app grainflow_dev_flags)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(name MATCHES "_mpi$")
    target_link_libraries(${name} PRIVATE grainflow::mpi)
  endif()
endforeach()
foreach(name water_bed air_bed)
  target_link_libraries(${name} PRIVATE grainflow_bed_program)
endforeach()
# water_bed_mpi and air_bed_mpi: the run over ranks compiled once for both.
if(GRAINFLOW_MPI)
  add_library(grainflow_bed_program_mpi STATIC common/fluidized_bed_mpi.cpp)
  target_link_libraries(grainflow_bed_program_mpi PUBLIC grainflow_bed_program grainflow::mpi)
  foreach(name water_bed_mpi air_bed_mpi)
    target_link_libraries(${name} PRIVATE grainflow_bed_program_mpi)
  endforeach()
endif()
# Examples are tests: each registers its small default run in examples/tests.cmake.
if(GRAINFLOW_BUILD_TESTS)
  include(${CMAKE_CURRENT_SOURCE_DIR}/tests.cmake OPTIONAL)
endif()
