cmake_minimum_required(VERSION 3.25)
project(grainpress VERSION 0.1 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(GP_NATIVE "Optimise for this machine's processor (-march=native)" ON)
option(GP_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

# Floating point: no contraction into FMAs, so the elastic and plastic bond
# kernels compute the same bits while no bond yields, and results do not
# depend on what the compiler chose to fuse. No errno from sqrt: the kernels
# never take the root of a negative number, and the check costs a branch.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-math-errno)
if(GP_NATIVE)
  add_compile_options(-march=native)
endif()
if(GP_SANITIZE)
  # Undefined behaviour stops the process (as an ASan report does), so a test
  # cannot pass over a report.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

find_package(OpenMP REQUIRED)
include(GNUInstallDirs)
# The installed binary keeps the run paths of the libraries it was linked
# with outside the system's directories (an HDF5 or Open MPI of a cluster's
# modules, say), so it starts without LD_LIBRARY_PATH, as the built one does.
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON CACHE BOOL "Keep the link path's run paths in installed binaries")

# The campaign schema is compiled in (a raw string generated from the .json
# file), as the results schema is (campaign/CMakeLists.txt), so the binary
# needs no source tree; editing the .json file re-runs CMake. Generated here,
# before the fuzz branch, because the fuzz targets compile the campaign loader
# too (tests/fuzz/CMakeLists.txt).
set(GP_CAMPAIGN_SCHEMA_FILE ${PROJECT_SOURCE_DIR}/schemas/campaign.schema.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${GP_CAMPAIGN_SCHEMA_FILE})
file(READ ${GP_CAMPAIGN_SCHEMA_FILE} GP_CAMPAIGN_SCHEMA_JSON)
string(FIND "${GP_CAMPAIGN_SCHEMA_JSON}" ")gp_json\"" GP_DELIMITER_AT)
if(NOT GP_DELIMITER_AT EQUAL -1)
  message(FATAL_ERROR "${GP_CAMPAIGN_SCHEMA_FILE} contains ')gp_json\"', the raw string's delimiter "
                      "(campaign/spec/campaign_schema.cpp.in): change the delimiter")
endif()
set(GP_CAMPAIGN_SCHEMA_SOURCE ${PROJECT_BINARY_DIR}/generated/campaign_schema.cpp)
configure_file(campaign/spec/campaign_schema.cpp.in ${GP_CAMPAIGN_SCHEMA_SOURCE} @ONLY)

# The version string (core/version.hpp): project version and `git describe`
# of the source tree, taken when CMake configures. Generated here, before the
# fuzz branch, because the fuzz targets compile the data reader, which writes it.
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE GP_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GP_GIT_DESCRIBE)
  set(GP_GIT_DESCRIBE unknown)
endif()
set(GP_VERSION_SOURCE ${PROJECT_BINARY_DIR}/generated/version.cpp)
configure_file(core/version.cpp.in ${GP_VERSION_SOURCE} @ONLY)

# The fuzz preset builds the fuzz targets and nothing else (tests/fuzz).
option(GP_FUZZ "Build only the libFuzzer targets (clang; the fuzz preset)" OFF)
if(GP_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(core)
add_subdirectory(domain)
add_subdirectory(campaign)

# Installation (GNUInstallDirs; `cmake --install BUILD --prefix PREFIX`):
#   bin/grainpress                     the command (needs nothing else installed)
#   bin/grainpress-{plot,analyse,accuracy}   tools/plot, tools/analyse, tools/accuracy
#   share/grainpress/python/grainpress_analysis   their package
#   share/grainpress/schemas/          campaign.schema.json, results.sql, checkpoint.md
#   share/grainpress/campaigns/        the shipped campaigns, as examples
#   share/doc/grainpress/              README.md, docs/campaigns.md, tools/PLOTS.md
# The scripts find their package relative to their own directory: next to
# them in the source tree (tools/), else the path from BINDIR to the package's
# directory, written into the installed copies here (GP_PYTHON_FROM_BIN in the
# scripts). The campaigns sit next to schemas/ as in the source tree, so their
# `$schema=../schemas/campaign.schema.json` editor hint still resolves.
install(TARGETS grainpress RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(GP_PYTHON_DIR ${CMAKE_INSTALL_DATADIR}/grainpress/python)
file(RELATIVE_PATH GP_PYTHON_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/grainpress/python)
foreach(tool plot analyse accuracy)
  set(src ${PROJECT_SOURCE_DIR}/tools/${tool})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})
  file(READ ${src} text)
  set(marker "GP_PYTHON_FROM_BIN = \"../share/grainpress/python\"")
  string(FIND "${text}" "${marker}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "tools/${tool}: no line '${marker}' to point the installed copy at its package")
  endif()
  string(REPLACE "${marker}" "GP_PYTHON_FROM_BIN = \"${GP_PYTHON_FROM_BIN}\"" text "${text}")
  file(WRITE ${PROJECT_BINARY_DIR}/install/grainpress-${tool} "${text}")
  install(PROGRAMS ${PROJECT_BINARY_DIR}/install/grainpress-${tool} DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
install(DIRECTORY tools/grainpress_analysis DESTINATION ${GP_PYTHON_DIR}
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(FILES schemas/campaign.schema.json schemas/results.sql schemas/checkpoint.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/grainpress/schemas)
file(GLOB GP_SHIPPED_CAMPAIGNS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/campaigns/*.yaml)
install(FILES ${GP_SHIPPED_CAMPAIGNS} DESTINATION ${CMAKE_INSTALL_DATADIR}/grainpress/campaigns)
install(FILES README.md docs/campaigns.md tools/PLOTS.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(tools/bench)
