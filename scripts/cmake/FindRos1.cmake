# Finds the ROS 1 client library, tf2 and the message headers of the bridge
# (drivers/ros) as Debian 12 ships them (libroscpp-dev, libtf2-ros-dev,
# lib{sensor,geometry,std,visualization,diagnostic,actionlib}-msgs-dev),
# without catkin: the libraries are plain shared objects in the multiarch
# folder, the messages header-only. roscpp.pc exists but requires .pc files
# Debian does not ship for every dependency, hence plain find_library.
#
# Result: Ros1_FOUND and the imported target Ros1::Ros1.
find_path(Ros1_ROSCPP_INCLUDE_DIR ros/node_handle.h)
find_path(Ros1_TF2_ROS_INCLUDE_DIR tf2_ros/buffer.h)
find_path(Ros1_MSGS_INCLUDE_DIR visualization_msgs/MarkerArray.h)
find_path(Ros1_DIAGNOSTIC_MSGS_INCLUDE_DIR diagnostic_msgs/DiagnosticArray.h)
find_path(Ros1_ACTIONLIB_MSGS_INCLUDE_DIR actionlib_msgs/GoalStatusArray.h)
find_path(Ros1_GEOMETRY_MSGS_INCLUDE_DIR geometry_msgs/PoseStamped.h)
find_library(Ros1_ROSCPP_LIBRARY roscpp)
find_library(Ros1_ROSCONSOLE_LIBRARY rosconsole)
find_library(Ros1_ROSCPP_SERIALIZATION_LIBRARY roscpp_serialization)
find_library(Ros1_ROSTIME_LIBRARY rostime)
find_library(Ros1_XMLRPCPP_LIBRARY xmlrpcpp)
find_library(Ros1_CPP_COMMON_LIBRARY cpp_common)
find_library(Ros1_TF2_ROS_LIBRARY tf2_ros)
find_library(Ros1_TF2_LIBRARY tf2)
find_program(Ros1_ROSMASTER rosmaster)  # only the tests need it

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(Ros1 REQUIRED_VARS
  Ros1_ROSCPP_LIBRARY Ros1_ROSCONSOLE_LIBRARY Ros1_ROSCPP_SERIALIZATION_LIBRARY Ros1_ROSTIME_LIBRARY
  Ros1_XMLRPCPP_LIBRARY Ros1_CPP_COMMON_LIBRARY Ros1_TF2_ROS_LIBRARY Ros1_TF2_LIBRARY
  Ros1_ROSCPP_INCLUDE_DIR Ros1_TF2_ROS_INCLUDE_DIR Ros1_MSGS_INCLUDE_DIR Ros1_DIAGNOSTIC_MSGS_INCLUDE_DIR
  Ros1_ACTIONLIB_MSGS_INCLUDE_DIR Ros1_GEOMETRY_MSGS_INCLUDE_DIR)

if(Ros1_FOUND AND NOT TARGET Ros1::Ros1)
  add_library(Ros1::Ros1 INTERFACE IMPORTED)
  set_target_properties(Ros1::Ros1 PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${Ros1_ROSCPP_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES
      "${Ros1_ROSCPP_LIBRARY};${Ros1_TF2_ROS_LIBRARY};${Ros1_TF2_LIBRARY};${Ros1_ROSCONSOLE_LIBRARY};${Ros1_ROSCPP_SERIALIZATION_LIBRARY};${Ros1_ROSTIME_LIBRARY};${Ros1_XMLRPCPP_LIBRARY};${Ros1_CPP_COMMON_LIBRARY};boost_system")
endif()
mark_as_advanced(Ros1_ROSCPP_INCLUDE_DIR Ros1_TF2_ROS_INCLUDE_DIR Ros1_MSGS_INCLUDE_DIR Ros1_DIAGNOSTIC_MSGS_INCLUDE_DIR
                 Ros1_ACTIONLIB_MSGS_INCLUDE_DIR Ros1_GEOMETRY_MSGS_INCLUDE_DIR Ros1_ROSCPP_LIBRARY
                 Ros1_ROSCONSOLE_LIBRARY Ros1_ROSCPP_SERIALIZATION_LIBRARY Ros1_ROSTIME_LIBRARY Ros1_XMLRPCPP_LIBRARY
                 Ros1_CPP_COMMON_LIBRARY Ros1_TF2_ROS_LIBRARY Ros1_TF2_LIBRARY Ros1_ROSMASTER)
