find_package(Catch2 2.13 REQUIRED CONFIG)
include(Catch)

# One Catch2 main, compiled once for every test program.
add_library(grainflow_catch_main STATIC catch_main.cpp)
target_link_libraries(grainflow_catch_main PUBLIC Catch2::Catch2 grainflow_dev_flags)
if(GRAINFLOW_SANITIZE)
  # GCC 12 at -O1 with the sanitizers reports a false "may be used uninitialized" inside
  # libstdc++'s std::regex, which Catch2's main instantiates; this translation unit is Catch2's.
  target_compile_options(grainflow_catch_main PRIVATE -Wno-maybe-uninitialized)
endif()

# One test program per area: every tests/<area>/*.cpp joins test_<area>.
file(GLOB _areas LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(area IN LISTS _areas)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${area} AND NOT area MATCHES "^(consumer|mpi)$")
    file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
    if(_sources)
      add_executable(test_${area} ${_sources})
      target_link_libraries(test_${area} PRIVATE grainflow_catch_main grainflow::io grainflow::app grainflow_dev_flags)
      target_compile_definitions(test_${area} PRIVATE GRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        GRAINFLOW_BINARY_DIR="${PROJECT_BINARY_DIR}")
      catch_discover_tests(test_${area} TEST_PREFIX "${area}: " PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2")
    endif()
  endif()
endforeach()

# A downstream project that finds the installed package and builds against it.
add_test(NAME "package: downstream find_package consumer"
  COMMAND ${CMAKE_COMMAND} -DGRAINFLOW_BINARY_DIR=${PROJECT_BINARY_DIR}
          -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DGUIDE_MD=${PROJECT_SOURCE_DIR}/docs/guide.md
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
# The longest test (it compiles three programs, about 45 s): started first under ctest -j, so it
# compiles beside the others instead of after them (a fresh clone has no timings for ctest to
# order by).
set_tests_properties("package: downstream find_package consumer" PROPERTIES COST 10000)

# The MPI tests (-DGRAINFLOW_MPI=ON): one program (MPI started by a Catch2 listener in it), run on
# 1, 2 and 3 ranks (more ranks than cores: --oversubscribe), one thread per rank.
if(GRAINFLOW_MPI)
  file(GLOB _mpi_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_*.cpp)
  add_executable(test_mpi ${_mpi_sources})
  target_link_libraries(test_mpi PRIVATE grainflow_catch_main grainflow::mpi grainflow::io grainflow_dev_flags)
  foreach(ranks 1 2 3)
    add_test(NAME "mpi: ${ranks} ranks"
      COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} --oversubscribe ${MPIEXEC_PREFLAGS}
              $<TARGET_FILE:test_mpi> ${MPIEXEC_POSTFLAGS})
    # Open MPI refuses to start as root (CI runs as root) unless told twice that it is meant;
    # LeakSanitizer reports Open MPI's own allocations at exit, which are not grainflow's.
    set_tests_properties("mpi: ${ranks} ranks" PROPERTIES PROCESSORS ${ranks}
      ENVIRONMENT "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;ASAN_OPTIONS=detect_leaks=0")
  endforeach()
endif()
