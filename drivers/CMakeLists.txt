# vsgrasp_drivers: the camera, arm and pan-tilt interfaces the controller
# sees, and the real drivers behind them (recorded datasets, OpenNI2).
# Depends on vsgrasp_clouds only. The MuJoCo simulation is vsgrasp_sim (sim/).
add_library(vsgrasp_drivers
  src/dataset_camera.cpp
  src/openni2_camera.cpp
  src/pan_tilt_history.cpp
)
target_include_directories(vsgrasp_drivers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_drivers PUBLIC vsgrasp_clouds PRIVATE ${PCL_IO_LIBRARIES})
