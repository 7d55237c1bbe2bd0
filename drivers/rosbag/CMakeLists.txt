# vsgrasp_rosbag: ROS 1 bags as frame sources and organised PointCloud2 bags
# written from frames, through Debian's rosbag_storage (no catkin, no ROS
# runtime: FindRos1Bag.cmake). Only with VSGRASP_WITH_ROSBAG; vsgrasp_clouds
# reaches it through openFrameSource's factory registry, never links ROS.
# Not installed or exported: the vsgrasp program links it, and the installed
# package stays free of ROS.
add_library(vsgrasp_rosbag STATIC src/bag_frame_source.cpp src/bag_structure.cpp src/frame_messages.cpp)
target_include_directories(vsgrasp_rosbag PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_rosbag PUBLIC vsgrasp_clouds PRIVATE Ros1Bag::Ros1Bag)
