# Benchmarks: built with the project, run by tools/bench/run (never by tests).
file(GLOB GP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${GP_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE gp_core)
  if(name STREQUAL "bench_comm" OR name STREQUAL "bench_core")
    # bench_comm: the decomposition's rules, counted without MPI calls;
    # bench_core: its models under mpirun over the decomposition
    target_link_libraries(${name} PRIVATE gp_domain)
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
