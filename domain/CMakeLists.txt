# The domain decomposition over MPI: the one layer of the simulator that
# links MPI (core/ stays MPI-free).
find_package(MPI REQUIRED COMPONENTS CXX)
file(GLOB GP_DOMAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gp_domain STATIC ${GP_DOMAIN_SOURCES})
target_include_directories(gp_domain PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gp_domain PUBLIC gp_core MPI::MPI_CXX)
