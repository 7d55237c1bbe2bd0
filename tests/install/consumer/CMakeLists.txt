# A project outside vsgrasp that uses the installed package, as a user's would.
cmake_minimum_required(VERSION 3.20)
project(vsgrasp_consumer LANGUAGES C CXX)  # C: PCL's VTK dependency links MPI::MPI_C

find_package(vsgrasp 0.1 CONFIG REQUIRED)

add_executable(consumer main.cpp)
# No compile definitions or standard set here: they must come from vsgrasp::.
target_link_libraries(consumer PRIVATE vsgrasp::perception)
target_compile_definitions(consumer PRIVATE CONSUMER_CONFIG_DIR="${vsgrasp_CONFIG_DIR}"
                                            CONSUMER_MODULE_DIR="${vsgrasp_MODULE_DIR}")
