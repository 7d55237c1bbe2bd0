# vsgrasp_grasp: the grasp task (visual servoing, outcomes) on the driver
# interfaces as a loop over explicit blocks (src/blocks/), and campaign bookkeeping.
# Depends on perception and drivers (drivers/rosbag2 for run.mcap); no simulator (simulated trials are experiments/).
# A servo law is one file in src/servo_laws/ (and its line in registry.cpp): no list to edit here.
file(GLOB servo_law_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/servo_laws/*.cpp)
add_library(vsgrasp_grasp
  src/grasp_config.cpp
  src/grasp_judge.cpp
  src/method_profile.cpp
  src/grasp_task.cpp
  src/block_params.cpp
  src/blocks/object_localiser.cpp
  src/blocks/gripper_track.cpp
  src/blocks/approach_plan.cpp
  src/blocks/camera_focus.cpp
  src/blocks/visual_servo.cpp
  src/blocks/grasp_sequencer.cpp
  src/blocks/camera_arm_calibration.cpp
  ${servo_law_sources}
  src/run_record.cpp
  src/run_mcap.cpp
  src/fault_injection.cpp
)
target_include_directories(vsgrasp_grasp PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_grasp PUBLIC vsgrasp_perception vsgrasp_drivers nlohmann_json::nlohmann_json)
target_link_libraries(vsgrasp_grasp PRIVATE vsgrasp_rosbag2)  # run.mcap (run_mcap.h)
vsgrasp_install_library(vsgrasp_grasp)

# vsgrasp_experiments (experiments/): campaigns, and with the simulation the
# simulated trial, its referee and reference databases: above both the grasp
# task and the simulated drivers.
add_subdirectory(experiments)

# The `vsgrasp` command-line tool. A command is one file that registers itself
# (cli/command_registry.h); the folder it is in says what it needs:
# cli/commands/ always, sim/ VSGRASP_WITH_SIM, ros/ VSGRASP_WITH_ROS, ros_sim/
# both, no_sim/ only without the simulation. No list to edit here.
file(GLOB cli_commands CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/commands/*.cpp)
file(GLOB cli_sim_commands CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/commands/sim/*.cpp)
file(GLOB cli_ros_commands CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/commands/ros/*.cpp)
file(GLOB cli_ros_sim_commands CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/commands/ros_sim/*.cpp)
file(GLOB cli_no_sim_commands CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/commands/no_sim/*.cpp)
add_executable(vsgrasp cli/main.cpp cli/command_registry.cpp ${cli_commands})
target_include_directories(vsgrasp PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)  # the commands' shared headers
if(VSGRASP_WITH_SIM)
  target_sources(vsgrasp PRIVATE ${cli_sim_commands})
  target_link_libraries(vsgrasp PRIVATE vsgrasp_sim)
  target_compile_definitions(vsgrasp PRIVATE VSGRASP_WITH_SIM=1)
else()
  target_sources(vsgrasp PRIVATE ${cli_no_sim_commands})
  target_compile_definitions(vsgrasp PRIVATE VSGRASP_WITH_SIM=0)
endif()
target_link_libraries(vsgrasp PRIVATE vsgrasp_experiments vsgrasp_grasp vsgrasp_clouds vsgrasp_perception vsgrasp_drivers CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(vsgrasp PRIVATE vsgrasp_dynamixel)  # pan-tilt, bench dynamixel
vsgrasp_unity(vsgrasp)
# -rdynamic: the crash handler's backtrace names our functions (clouds/crash_handler.h).
set_target_properties(vsgrasp PROPERTIES ENABLE_EXPORTS ON)
vsgrasp_install_program(vsgrasp)

# `bench segment`'s PCL peers: pcl_features and pcl_segmentation load only
# when a peer runs (pcl_peer.h). Headers only from vsgrasp_clouds (Cloud).
vsgrasp_add_module(vsgrasp_pcl_peer cli/pcl_peer.cpp)
target_include_directories(vsgrasp_pcl_peer PRIVATE $<TARGET_PROPERTY:vsgrasp_clouds,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(vsgrasp_pcl_peer PRIVATE $<TARGET_PROPERTY:vsgrasp_clouds,INTERFACE_COMPILE_DEFINITIONS>)
target_link_libraries(vsgrasp_pcl_peer PRIVATE ${PCL_FEATURES_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES})
add_dependencies(vsgrasp vsgrasp_pcl_peer)

# `bench read` (and every frame-reading command) reads ROS bags (drivers/rosbag) only with VSGRASP_WITH_ROSBAG.
vsgrasp_reads_bags(vsgrasp)

# `vsgrasp ros` (the task as a ROS 1 node) and `ros-sim` (the simulated robot as one)
# only with VSGRASP_WITH_ROS (drivers/ros).
if(VSGRASP_WITH_ROS)
  target_sources(vsgrasp PRIVATE ${cli_ros_commands})
  if(VSGRASP_WITH_SIM)
    target_sources(vsgrasp PRIVATE ${cli_ros_sim_commands})
  endif()
  target_link_libraries(vsgrasp PRIVATE vsgrasp_ros)
  target_compile_definitions(vsgrasp PRIVATE VSGRASP_WITH_ROS=1)
else()
  target_compile_definitions(vsgrasp PRIVATE VSGRASP_WITH_ROS=0)
endif()
