# vsgrasp_ros: the ROS 1 bridge (camera, arm, pan-tilt and referee on topics;
# markers, state and outcome out) on Debian's roscpp and tf2, without catkin
# (FindRos1.cmake). Only with VSGRASP_WITH_ROS; shares the sensor_msgs
# conversions of vsgrasp_rosbag. Not installed: the vsgrasp program links it.
add_library(vsgrasp_ros STATIC src/ros_bridge.cpp src/ros_robot_side.cpp)
target_include_directories(vsgrasp_ros PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_ros PUBLIC vsgrasp_drivers PRIVATE vsgrasp_rosbag Ros1::Ros1 Ros1Bag::Ros1Bag)
