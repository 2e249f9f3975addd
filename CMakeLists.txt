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
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP REQUIRED)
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

# The fuzz preset builds the fuzz targets and nothing else (tests/fuzz).
option(GP_FUZZ "Build only the libFuzzer targets (clang; the fuzz preset)" OFF)
if(GP_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(core)
add_subdirectory(campaign)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(tools/bench)
