# The simulator library: no YAML, SQLite or HDF5 in here.
file(GLOB_RECURSE GP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gp_core STATIC ${GP_CORE_SOURCES})
target_include_directories(gp_core PUBLIC ${PROJECT_SOURCE_DIR})
# The version string (core/version.hpp): project version and `git describe`
# of the source tree, taken when CMake configures.
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE GP_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GP_GIT_DESCRIBE)
  set(GP_GIT_DESCRIBE unknown)
endif()
configure_file(version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp @ONLY)
target_sources(gp_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp)
find_package(Qhull REQUIRED)
# Qhull through its reentrant C library only: linking libqhullcpp as well
# replaces qh_fprintf with its C++ version, which aborts when the C interface
# reports a degenerate hull (seen in the debug build).
target_link_libraries(gp_core PUBLIC OpenMP::OpenMP_CXX Qhull::qhull_r)
