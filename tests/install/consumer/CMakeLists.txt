# A project outside vsgrasp that uses the installed package, as a user's would.
cmake_minimum_required(VERSION 3.20)
project(vsgrasp_consumer LANGUAGES C CXX)  # C: PCL's VTK dependency links MPI::MPI_C

find_package(vsgrasp 0.1 CONFIG REQUIRED)

set(libs vsgrasp::clouds vsgrasp::perception vsgrasp::drivers vsgrasp::grasp vsgrasp::experiments vsgrasp::viewer)
if(vsgrasp_WITH_SIM)
  list(APPEND libs vsgrasp::sim)
endif()
foreach(t ${libs})
  if(NOT TARGET ${t})
    message(FATAL_ERROR "find_package(vsgrasp) gave no ${t}")
  endif()
endforeach()

add_executable(consumer main.cpp)
# No compile definitions or standard set here: they must come from vsgrasp::.
# Every target linked: their (static) link interfaces must resolve.
target_link_libraries(consumer PRIVATE ${libs})
target_compile_definitions(consumer PRIVATE CONSUMER_CONFIG_DIR="${vsgrasp_CONFIG_DIR}"
                                            CONSUMER_MODULE_DIR="${vsgrasp_MODULE_DIR}")
