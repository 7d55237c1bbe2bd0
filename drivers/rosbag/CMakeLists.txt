# vsgrasp_rosbag: ROS 1 bags as frame sources and organised PointCloud2 bags
# written from frames, through Debian's rosbag_storage (no catkin, no ROS
# runtime: FindRos1Bag.cmake). Only with VSGRASP_WITH_ROSBAG; vsgrasp_clouds
# reaches it through openFrameSource's factory registry, never links ROS.
# Not installed or exported: the vsgrasp program links it, and the installed
# package stays free of ROS.
add_library(vsgrasp_rosbag STATIC src/bag_frame_source.cpp src/bag_structure.cpp src/frame_messages.cpp)
target_include_directories(vsgrasp_rosbag PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# The structure check (bag_structure.cpp) decompresses bz2 / lz4 chunks as
# rosbag_storage does: libbz2 and ROS's roslz4 (libroslz4-dev; both are
# dependencies of librosbag-storage-dev).
find_package(BZip2 REQUIRED)
find_path(VSGRASP_ROSLZ4_INCLUDE_DIR roslz4/lz4s.h REQUIRED)
find_library(VSGRASP_ROSLZ4_LIBRARY roslz4 REQUIRED)
mark_as_advanced(VSGRASP_ROSLZ4_INCLUDE_DIR VSGRASP_ROSLZ4_LIBRARY)
target_include_directories(vsgrasp_rosbag SYSTEM PRIVATE ${VSGRASP_ROSLZ4_INCLUDE_DIR})
target_link_libraries(vsgrasp_rosbag PUBLIC vsgrasp_clouds PRIVATE Ros1Bag::Ros1Bag BZip2::BZip2 ${VSGRASP_ROSLZ4_LIBRARY})
