# vsgrasp_drivers: the camera, arm and pan-tilt interfaces the controller
# sees, and the real drivers behind them (recorded datasets, OpenNI2).
# Depends on vsgrasp_clouds only. The MuJoCo simulation is vsgrasp_sim (sim/).

# The arm's nominal kinematics from its URDF: urdfdom reads it, Orocos KDL computes
# (arm_kinematics.cpp only). Not kdl_parser: Debian's libkdl_parser links the ROS 1
# runtime (roscpp, rosconsole, log4cxx, libpython: 44 libraries) and its CMake config
# needs ROS's Python packages.
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
add_library(vsgrasp_drivers
  src/arm_kinematics.cpp
  src/dataset_camera.cpp
  src/openni2_camera.cpp
  src/camera_mount.cpp
  src/clock_mapped_pan_tilt.cpp
)
target_include_directories(vsgrasp_drivers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_drivers PUBLIC vsgrasp_clouds PRIVATE ${PCL_IO_LIBRARIES}
                      PRIVATE ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model)
target_include_directories(vsgrasp_drivers PRIVATE ${orocos_kdl_INCLUDE_DIRS})
vsgrasp_install_library(vsgrasp_drivers)

# The Dynamixel X-series pan-tilt (Protocol 2.0 over Boost.Asio) and its simulated bus.
add_subdirectory(dynamixel)
