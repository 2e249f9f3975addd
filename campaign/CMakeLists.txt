# The workflow engine and the grainpress command.
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(valijson REQUIRED)

file(GLOB_RECURSE GP_CAMPAIGN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER GP_CAMPAIGN_SOURCES EXCLUDE REGEX ".*/cli/main\\.cpp$")
add_library(gp_campaign STATIC ${GP_CAMPAIGN_SOURCES})
# The results schema is compiled in (a raw string generated from the .sql file),
# so the binary needs no source tree; editing the .sql file re-runs CMake.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schemas/results.sql)
file(READ ${PROJECT_SOURCE_DIR}/schemas/results.sql GP_RESULTS_SQL)
configure_file(store/results_schema.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/results_schema.cpp @ONLY)
target_sources(gp_campaign PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/results_schema.cpp)
target_include_directories(gp_campaign PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(gp_campaign PUBLIC GP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(gp_campaign PUBLIC gp_core CLI11::CLI11 spdlog::spdlog yaml-cpp SQLite::SQLite3
                      ${HDF5_C_LIBRARIES} MPI::MPI_CXX valijson)

add_executable(grainpress cli/main.cpp)
target_link_libraries(grainpress PRIVATE gp_campaign)
set_target_properties(grainpress PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
include(${PROJECT_SOURCE_DIR}/cmake/manpage.cmake)  # man page and bash completion, installed
