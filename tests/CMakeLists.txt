# Catch2 v2 tests. One executable; tests tagged [long] are the long physics
# checks and get their own ctest label ("long"); the rest are "unit".
find_package(Catch2 REQUIRED)
include(Catch)

file(GLOB GP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(grainpress_tests ${GP_TEST_SOURCES})
target_link_libraries(grainpress_tests PRIVATE gp_campaign Catch2::Catch2)
target_compile_definitions(grainpress_tests PRIVATE GP_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                           GP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           GP_BINARY="$<TARGET_FILE:grainpress>")
add_dependencies(grainpress_tests grainpress)
# The program tests/test_domain.cpp runs under mpirun: a scene of
# tests/domain_scenes.hpp on the domain decomposition.
add_executable(domain_probe mpi/domain_probe.cpp)
target_include_directories(domain_probe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(domain_probe PRIVATE gp_domain)
target_compile_definitions(grainpress_tests PRIVATE GP_DOMAIN_PROBE="$<TARGET_FILE:domain_probe>")
add_dependencies(grainpress_tests domain_probe)
catch_discover_tests(grainpress_tests TEST_SPEC "~[long]" TEST_PREFIX "unit: " PROPERTIES LABELS unit)
catch_discover_tests(grainpress_tests TEST_SPEC "[long]" TEST_PREFIX "long: " PROPERTIES LABELS long)
# The sanitizer pass of tools/test (the `sanitize` preset: ASan and UBSan):
# the fault, resume, input and I/O tests, whose subjects are where memory
# errors hide, and the force, integrator and neighbour tests of the core.
# Not MPI (Open MPI's own allocations are reported at exit), not [long], and
# not the thread-count bit tests ([threads]: tens of thousands of particles,
# a minute each under ASan, and a data race is ThreadSanitizer's to find) nor
# the shared-trajectory runs ([shared]: the resume and fault tests run the
# trunk and branch code already).
# HDF5's known leaks inside its own calls are suppressed by name
# (sanitize/lsan.supp), nothing of the project's.
set(GP_SANITIZE_TAGS faults resume hostile checkpoint io cli store spec forces integrate guard neighbor plasticity
    strain nonaffine domain)
set(GP_SANITIZE_SPEC "")
foreach(tag IN LISTS GP_SANITIZE_TAGS)
  string(APPEND GP_SANITIZE_SPEC "[${tag}]~[mpi]~[long]~[threads]~[shared],")
endforeach()
string(REGEX REPLACE ",$" "" GP_SANITIZE_SPEC "${GP_SANITIZE_SPEC}")
catch_discover_tests(grainpress_tests TEST_SPEC "${GP_SANITIZE_SPEC}" TEST_PREFIX "sanitize: "
                     PROPERTIES LABELS sanitize
                     ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitize/lsan.supp:print_suppressions=0")

# Python analysis and figures (tools/plot, tools/analyse, tools/grainpress_analysis):
# unittest on synthetic data, no C++ build needed. Debian's python3 (numpy and
# matplotlib from its packages), not whatever python3 comes first on PATH.
find_program(GP_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT GP_SYSTEM_PYTHON3)
  find_program(GP_SYSTEM_PYTHON3 python3)
endif()
add_test(NAME "unit: python analysis"
         COMMAND ${GP_SYSTEM_PYTHON3} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/python -v)
set_tests_properties("unit: python analysis" PROPERTIES LABELS unit TIMEOUT 300)

# The Python tools and their tests checked by Debian's pyflakes3 (unused
# imports and names, undefined names, redefinitions): under a second. Missing
# pyflakes3 fails the test with a message (tools/install-deps installs it).
find_program(GP_PYFLAKES3 pyflakes3)
set(GP_PYTHON_LINTED tools/grainpress_analysis tools/plot tools/analyse tools/accuracy tests/python)
if(GP_PYFLAKES3)
  add_test(NAME "unit: pyflakes3 finds nothing in the Python tools and tests"
           COMMAND ${GP_PYFLAKES3} ${GP_PYTHON_LINTED} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
else()
  add_test(NAME "unit: pyflakes3 finds nothing in the Python tools and tests"
           COMMAND sh -c "echo 'pyflakes3 not found: tools/install-deps installs it' >&2; exit 1")
endif()
set_tests_properties("unit: pyflakes3 finds nothing in the Python tools and tests" PROPERTIES LABELS unit TIMEOUT 60)

# tools/plot on a real database (the quick start plus a tiny bulk solid): ~1 min.
add_test(NAME "long: tools/plot on the quick start's database"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_real_db.sh $<TARGET_FILE:grainpress> ${CMAKE_SOURCE_DIR}
                 ${GP_SYSTEM_PYTHON3})
set_tests_properties("long: tools/plot on the quick start's database" PROPERTIES LABELS long TIMEOUT 900)

# The files the binary writes (checkpoint, dump, exported data file) read by
# h5py, MDAnalysis and ASE (tests/python/test_standard_readers.py): ~3 s.
add_test(NAME "unit: standard readers on the binary's files"
         COMMAND ${GP_SYSTEM_PYTHON3} -m unittest -v test_standard_readers
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
set_tests_properties("unit: standard readers on the binary's files" PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "GRAINPRESS_BINARY=$<TARGET_FILE:grainpress>")

# An installed grainpress needs no source tree: cmake --install into a
# temporary prefix, then validate, run and analyse from elsewhere (issue 23).
# The tiny campaign takes seconds; the real quick start about a minute.
add_test(NAME "unit: an installed grainpress validates, runs and analyses with no source tree"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_prefix.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${GP_SYSTEM_PYTHON3} tiny)
set_tests_properties("unit: an installed grainpress validates, runs and analyses with no source tree"
                     PROPERTIES LABELS unit TIMEOUT 300)
add_test(NAME "long: the quick start runs from an installed grainpress"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_prefix.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${GP_SYSTEM_PYTHON3} quickstart)
set_tests_properties("long: the quick start runs from an installed grainpress" PROPERTIES LABELS long TIMEOUT 900)
