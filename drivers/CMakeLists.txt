# vsgrasp_drivers: camera, pan-tilt and arm interfaces; recorded datasets,
# OpenNI2 and the MuJoCo simulation behind them. Depends on vsgrasp_clouds.
find_package(mujoco REQUIRED)
add_library(vsgrasp_drivers
  src/dataset_camera.cpp
  src/depth_sensor_model.cpp
  src/mujoco_world.cpp
  src/sim_assets.cpp
  src/sim_config.cpp
  src/sim_cell.cpp
  src/openni2_camera.cpp
  src/sim_arm.cpp
)
target_include_directories(vsgrasp_drivers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_drivers PUBLIC vsgrasp_clouds PUBLIC mujoco::mujoco PRIVATE EGL ${PCL_IO_LIBRARIES})
vsgrasp_install_library(vsgrasp_drivers)
