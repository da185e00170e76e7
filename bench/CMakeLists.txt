# Every bench/*.cpp is a benchmark program of the same name; benchmarks are never ctests.
file(GLOB _programs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS _programs)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE grainflow::io grainflow_dev_flags)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/examples)
endforeach()
