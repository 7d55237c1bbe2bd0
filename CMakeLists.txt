cmake_minimum_required(VERSION 3.20)
# C is enabled because PCL's VTK dependency links MPI::MPI_C (see docs/install.md).
project(vsgrasp VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VSGRASP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VSGRASP_BUILD_TESTS "Build the GoogleTest suites" ON)
# OFF: no MuJoCo anywhere (libmujoco-dev not needed); the simulated cell, trials
# and the viewer's live simulation are left out, everything else builds.
option(VSGRASP_WITH_SIM "Build the MuJoCo simulation (vsgrasp_sim) and the commands that need it" ON)
# ON: ROS 1 bags as frame sources and `record --to-bag` (drivers/rosbag), when
# Debian's librosbag-storage-dev and libsensor-msgs-dev are found; else OFF.
option(VSGRASP_WITH_ROSBAG "Read and write ROS 1 bags (drivers/rosbag) when Debian's ROS packages are found" ON)
# ON: the ROS 1 bridge (drivers/ros, `vsgrasp ros`, `vsgrasp ros-sim`) when Debian's
# roscpp, tf2 and message packages are found (and bags are on); else OFF.
option(VSGRASP_WITH_ROS "Build the ROS 1 bridge (drivers/ros) when Debian's roscpp and tf2 are found" ON)

if(VSGRASP_SANITIZE)
  # -O1 (after the build type's -O3, so it wins): CI builds the whole tree a second
  # time for this stage, and -O1 compiles much faster; ASan's own advice for speed.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -O1)
  add_link_options(-fsanitize=address,undefined)
  # Eigen (Core/util/Memory.h, line 35) takes glibc's malloc as 16-byte aligned
  # except under __SANITIZE_ADDRESS__, where its inline aligned_malloc/aligned_free
  # switch to the handmade pair (pointer stored 8 bytes before the block). The
  # precompiled PCL and OpenCV keep the plain pair, so a block PCL allocated and our
  # code freed (or the reverse) read 8 bytes outside it: the heap-buffer-overflow
  # in Eigen::internal::aligned_malloc from libpcl_io, and the report in PCL's
  # OrganizedMultiPlaneSegmentation (issue 18). Keep every translation unit on
  # the plain pair, as the libraries are; ASan's malloc is 16-byte aligned on x86-64.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# EIGEN_HAS_CXX17_OVERALIGN=0 is a PUBLIC definition of vsgrasp_clouds
# (clouds/CMakeLists.txt), so consumers of the installed package get it too.
# Warnings are this build's business only: not exported.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
# __FILE__ (in assert, CV_Assert, our errors) relative to the tree: no source or
# build path compiled into the binaries (install.consumer checks).
add_compile_options("-ffile-prefix-map=${PROJECT_SOURCE_DIR}/=" "-ffile-prefix-map=${PROJECT_BINARY_DIR}/=")

# Only the PCL components we use: keeps include paths and link lines short.
find_package(PCL 1.12 REQUIRED COMPONENTS common io filters features segmentation)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
if(VSGRASP_WITH_SIM)
  find_package(mujoco REQUIRED)  # here, not in drivers/sim: the sim tests link it too
endif()
if(VSGRASP_WITH_ROSBAG)
  list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/scripts/cmake)
  find_package(Ros1Bag)  # scripts/cmake/FindRos1Bag.cmake: no catkin
  if(NOT Ros1Bag_FOUND)  # a normal variable: the cached choice stays, found next time once installed
    message(STATUS "ROS 1 bag support OFF: librosbag-storage-dev / libsensor-msgs-dev not found")
    set(VSGRASP_WITH_ROSBAG OFF)
  endif()
endif()
if(VSGRASP_WITH_ROS AND VSGRASP_WITH_ROSBAG)
  find_package(Ros1)  # scripts/cmake/FindRos1.cmake: no catkin
  if(NOT Ros1_FOUND)
    message(STATUS "ROS 1 bridge OFF: libroscpp-dev / libtf2-ros-dev / the message packages not found")
    set(VSGRASP_WITH_ROS OFF)
  endif()
else()
  set(VSGRASP_WITH_ROS OFF)
endif()

include(scripts/cmake/VsgraspInstall.cmake)  # CMake helpers live in scripts/: the top level is fixed
include(scripts/cmake/VsgraspUnity.cmake)

# A program whose frame sources may be ROS bags: links the reader when it is built
# and tells main() (VSGRASP_WITH_ROSBAG 0/1) whether to register it.
function(vsgrasp_reads_bags target)
  target_link_libraries(${target} PRIVATE vsgrasp_rosbag2)  # ROS 2 recordings: always
  if(VSGRASP_WITH_ROSBAG)
    target_link_libraries(${target} PRIVATE vsgrasp_rosbag)
    target_compile_definitions(${target} PRIVATE VSGRASP_WITH_ROSBAG=1)
  else()
    target_compile_definitions(${target} PRIVATE VSGRASP_WITH_ROSBAG=0)
  endif()
endfunction()

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/clouds/version.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/vsgrasp/version.h @ONLY)

add_subdirectory(clouds)
add_subdirectory(perception)
add_subdirectory(drivers)
add_subdirectory(drivers/rosbag2)  # no ROS needed: always built
if(VSGRASP_WITH_ROSBAG)
  add_subdirectory(drivers/rosbag)
endif()
if(VSGRASP_WITH_ROS)
  add_subdirectory(drivers/ros)
endif()
if(VSGRASP_WITH_SIM)
  add_subdirectory(drivers/sim)
endif()
add_subdirectory(grasp)
add_subdirectory(viewer)
vsgrasp_install_package()

if(VSGRASP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
