# The `vsgrasp` command-line tool. The grasp library (servoing, task) joins
# here as it is written.
add_executable(vsgrasp
  cli/main.cpp
  cli/cmd_info.cpp
  cli/cmd_demo.cpp
  cli/cmd_segment.cpp
  cli/cmd_bench_segment.cpp
  cli/cmd_features.cpp
  cli/cmd_db.cpp
  cli/cmd_sim.cpp
  cli/pcl_peer.cpp
)
target_link_libraries(vsgrasp PRIVATE vsgrasp_clouds vsgrasp_perception vsgrasp_drivers ${PCL_FEATURES_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES} CLI11::CLI11 nlohmann_json::nlohmann_json)
