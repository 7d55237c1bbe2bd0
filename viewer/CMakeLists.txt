# vsgrasp_viewer: what the viewer shows (frames and overlays from clouds, datasets,
# grasp runs and live sources) and its PCLVisualizer front end; vsgrasp-viewer.
# scene_viewer.cpp is the only translation unit with PCL's VTK headers.
find_package(PCL 1.12 REQUIRED COMPONENTS visualization)
find_package(X11 REQUIRED)
add_library(vsgrasp_viewer
  src/view_frame.cpp
  src/scene_viewer.cpp
  src/display.cpp
)
target_include_directories(vsgrasp_viewer PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_viewer
  PUBLIC vsgrasp_perception vsgrasp_drivers
  PRIVATE vsgrasp_grasp ${PCL_VISUALIZATION_LIBRARIES} ${X11_LIBRARIES})  # grasp: the run record's reader
target_include_directories(vsgrasp_viewer PRIVATE ${X11_INCLUDE_DIR})

add_executable(vsgrasp-viewer app/main.cpp)
target_link_libraries(vsgrasp-viewer PRIVATE vsgrasp_viewer CLI11::CLI11)
