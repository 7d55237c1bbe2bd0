# vsgrasp_rosbag2: ROS 2 recordings (rosbag2 folders with SQLite .db3 or MCAP
# files, bare .mcap files) as frame sources, and MCAP / .db3 written from
# frames and grasp runs. Our own MCAP container, CDR and rosbag2 SQLite reading
# from their specifications: no ROS 2 (Debian 12 has none), only Debian's
# libzstd, liblz4 and libsqlite3. vsgrasp_clouds reaches it through
# openFrameSource's factory registry.
# Found here for a clear configure error; linked by name, so that the exported
# package (vsgrasp_grasp writes run.mcap through this library) needs no
# imported target of ours.
foreach(_lib zstd lz4 sqlite3)
  find_library(VSGRASP_${_lib}_LIBRARY ${_lib})
  if(NOT VSGRASP_${_lib}_LIBRARY)
    message(FATAL_ERROR "lib${_lib} not found: install libzstd-dev liblz4-dev libsqlite3-dev (scripts/setup.sh)")
  endif()
  mark_as_advanced(VSGRASP_${_lib}_LIBRARY)
endforeach()
add_library(vsgrasp_rosbag2 STATIC
  src/mcap_reader.cpp
  src/mcap_writer.cpp
  src/ros2_messages.cpp
  src/message_definitions.cpp
  src/sqlite_bag.cpp
  src/bag_metadata.cpp
  src/recording.cpp
  src/rosbag2_frame_source.cpp
  src/rosbag2_cloud_writer.cpp
)
target_include_directories(vsgrasp_rosbag2 PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_rosbag2 PUBLIC vsgrasp_clouds PRIVATE zstd lz4 sqlite3 yaml-cpp)
vsgrasp_install_library(vsgrasp_rosbag2)
