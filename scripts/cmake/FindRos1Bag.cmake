# Finds ROS 1 bag storage and the sensor_msgs headers as Debian 12 ships them
# (librosbag-storage-dev, libsensor-msgs-dev), without catkin.
#
# Not find_package(rosbag_storage CONFIG): that catkin config requires
# pluginlib, whose Debian config is ament's and runs Python (ament_package)
# at configure time. Not pkg-config either: rosbag_storage.pc requires a
# pluginlib.pc that Debian does not ship. rosbag/bag.h includes
# <pluginlib/class_loader.hpp>, which Debian installs in ROS 2's
# include/<package>/<package>/ layout, hence the extra include folders.
#
# Result: Ros1Bag_FOUND and the imported target Ros1Bag::Ros1Bag.
find_path(Ros1Bag_ROSBAG_INCLUDE_DIR rosbag/bag.h)
find_path(Ros1Bag_SENSOR_MSGS_INCLUDE_DIR sensor_msgs/PointCloud2.h)
find_path(Ros1Bag_PLUGINLIB_INCLUDE_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
find_path(Ros1Bag_CLASS_LOADER_INCLUDE_DIR class_loader/class_loader.hpp PATH_SUFFIXES class_loader)
find_path(Ros1Bag_RCUTILS_INCLUDE_DIR rcutils/logging_macros.h PATH_SUFFIXES rcutils)
find_path(Ros1Bag_RCPPUTILS_INCLUDE_DIR rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils)
find_path(Ros1Bag_AMENT_INDEX_INCLUDE_DIR ament_index_cpp/get_package_prefix.hpp PATH_SUFFIXES ament_index_cpp)
find_library(Ros1Bag_ROSBAG_STORAGE_LIBRARY rosbag_storage)
find_library(Ros1Bag_ROSTIME_LIBRARY rostime)
find_library(Ros1Bag_ROSCPP_SERIALIZATION_LIBRARY roscpp_serialization)
find_library(Ros1Bag_CPP_COMMON_LIBRARY cpp_common)
find_library(Ros1Bag_CONSOLE_BRIDGE_LIBRARY console_bridge)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(Ros1Bag REQUIRED_VARS
  Ros1Bag_ROSBAG_STORAGE_LIBRARY Ros1Bag_ROSTIME_LIBRARY Ros1Bag_ROSCPP_SERIALIZATION_LIBRARY
  Ros1Bag_CPP_COMMON_LIBRARY Ros1Bag_CONSOLE_BRIDGE_LIBRARY
  Ros1Bag_ROSBAG_INCLUDE_DIR Ros1Bag_SENSOR_MSGS_INCLUDE_DIR Ros1Bag_PLUGINLIB_INCLUDE_DIR
  Ros1Bag_CLASS_LOADER_INCLUDE_DIR Ros1Bag_RCUTILS_INCLUDE_DIR Ros1Bag_RCPPUTILS_INCLUDE_DIR
  Ros1Bag_AMENT_INDEX_INCLUDE_DIR)

if(Ros1Bag_FOUND AND NOT TARGET Ros1Bag::Ros1Bag)
  add_library(Ros1Bag::Ros1Bag INTERFACE IMPORTED)  # imported: its headers are SYSTEM (no warnings of theirs)
  set_target_properties(Ros1Bag::Ros1Bag PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES
      "${Ros1Bag_ROSBAG_INCLUDE_DIR};${Ros1Bag_SENSOR_MSGS_INCLUDE_DIR};${Ros1Bag_PLUGINLIB_INCLUDE_DIR};${Ros1Bag_CLASS_LOADER_INCLUDE_DIR};${Ros1Bag_RCUTILS_INCLUDE_DIR};${Ros1Bag_RCPPUTILS_INCLUDE_DIR};${Ros1Bag_AMENT_INDEX_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES
      "${Ros1Bag_ROSBAG_STORAGE_LIBRARY};${Ros1Bag_ROSTIME_LIBRARY};${Ros1Bag_ROSCPP_SERIALIZATION_LIBRARY};${Ros1Bag_CPP_COMMON_LIBRARY};${Ros1Bag_CONSOLE_BRIDGE_LIBRARY}")
endif()
mark_as_advanced(Ros1Bag_ROSBAG_INCLUDE_DIR Ros1Bag_SENSOR_MSGS_INCLUDE_DIR Ros1Bag_PLUGINLIB_INCLUDE_DIR
                 Ros1Bag_CLASS_LOADER_INCLUDE_DIR Ros1Bag_RCUTILS_INCLUDE_DIR Ros1Bag_RCPPUTILS_INCLUDE_DIR
                 Ros1Bag_AMENT_INDEX_INCLUDE_DIR Ros1Bag_ROSBAG_STORAGE_LIBRARY Ros1Bag_ROSTIME_LIBRARY
                 Ros1Bag_ROSCPP_SERIALIZATION_LIBRARY Ros1Bag_CPP_COMMON_LIBRARY Ros1Bag_CONSOLE_BRIDGE_LIBRARY)
