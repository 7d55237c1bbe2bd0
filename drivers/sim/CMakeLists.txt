# vsgrasp_sim: everything that includes MuJoCo: the world and its headless
# renderer, the work cell, asset generation, depth sensor models, the simulated
# arm, pan-tilt and camera, and MuJoCo's kinematics (bench kinematics' peer).
# The simulated driver layer: it depends on drivers and clouds only; simulated
# trials, their referee and databases are grasp/experiments. Built only with
# VSGRASP_WITH_SIM (default ON).
add_library(vsgrasp_sim
  src/mujoco_world.cpp
  src/mujoco_kinematics.cpp
  src/sim_assets.cpp
  src/sim_config.cpp
  src/sim_cell.cpp
  src/sim_clock.cpp
  src/scene_models.cpp
  src/depth_sensor_model.cpp
  src/sim_arm.cpp
)
target_include_directories(vsgrasp_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# MuJoCo stays PRIVATE: no public header of ours includes it.
target_link_libraries(vsgrasp_sim PUBLIC vsgrasp_drivers vsgrasp_clouds PRIVATE mujoco::mujoco EGL)
vsgrasp_install_library(vsgrasp_sim)
