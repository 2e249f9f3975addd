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
