# Fuzz targets (libFuzzer, clang only): the LAMMPS data reader, the campaign
# loader and the checkpoint reader, each on bytes the fuzzer makes. Built by
# the `fuzz` preset (GP_FUZZ=ON), which builds nothing else: the sources the
# three readers need are compiled here once, instrumented for coverage with
# AddressSanitizer and UBSan (-fsanitize=fuzzer-no-link,...), and each target
# links them with libFuzzer's main (-fsanitize=fuzzer,...). Run them with
# tests/fuzz/run.sh (tools/test does, for a few seconds each); docs/fuzzing.md
# has the longer run.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GP_FUZZ needs clang (libFuzzer): cmake --preset fuzz")
endif()

find_package(yaml-cpp REQUIRED)
find_package(valijson REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)

set(GP_FUZZ_SANITIZE address,undefined)
set(GP_FUZZ_FLAGS -fno-omit-frame-pointer -fno-sanitize-recover=undefined)

# Only what the readers reach: the state types, the effect table, the contact
# list (part of a System), the deformation (part of a checkpoint), the
# signal flag (the campaign loader polls it).
set(GP_FUZZ_SOURCES
    ${PROJECT_SOURCE_DIR}/core/state/bonds.cpp
    ${PROJECT_SOURCE_DIR}/core/state/box.cpp
    ${PROJECT_SOURCE_DIR}/core/state/particles.cpp
    ${PROJECT_SOURCE_DIR}/core/system/system.cpp
    ${PROJECT_SOURCE_DIR}/core/effects/effect_table.cpp
    ${PROJECT_SOURCE_DIR}/core/neighbor/contact_list.cpp
    ${PROJECT_SOURCE_DIR}/core/integrate/deformation.cpp
    ${PROJECT_SOURCE_DIR}/core/io/lammps_data.cpp
    ${PROJECT_SOURCE_DIR}/core/io/io_error.cpp  # the cause of a failed write, which the checkpoint writer reports
    ${PROJECT_SOURCE_DIR}/campaign/spec/canonical.cpp
    ${PROJECT_SOURCE_DIR}/campaign/spec/load_campaign.cpp
    ${PROJECT_SOURCE_DIR}/campaign/spec/schema_check.cpp
    ${PROJECT_SOURCE_DIR}/campaign/spec/yaml_path.cpp
    ${PROJECT_SOURCE_DIR}/campaign/run/signals.cpp
    ${PROJECT_SOURCE_DIR}/campaign/checkpoint/checkpoint.cpp
    ${PROJECT_SOURCE_DIR}/campaign/checkpoint/hdf5.cpp
    ${GP_CAMPAIGN_SCHEMA_SOURCE}  # the campaign schema, compiled in (top CMakeLists.txt)
    ${GP_VERSION_SOURCE})         # the version string the data writer prints (top CMakeLists.txt)
add_library(gp_fuzz_readers STATIC ${GP_FUZZ_SOURCES})
target_include_directories(gp_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(gp_fuzz_readers PUBLIC GP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(gp_fuzz_readers PUBLIC -fsanitize=fuzzer-no-link,${GP_FUZZ_SANITIZE} ${GP_FUZZ_FLAGS})
target_link_libraries(gp_fuzz_readers PUBLIC OpenMP::OpenMP_CXX yaml-cpp valijson ${HDF5_C_LIBRARIES})

foreach(target lammps_data campaign checkpoint)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE gp_fuzz_readers)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,${GP_FUZZ_SANITIZE})
endforeach()
