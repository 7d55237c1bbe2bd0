# vsgrasp_viewer: what the viewer shows (frames and overlays from clouds, datasets,
# grasp runs and live sources) and its PCLVisualizer front end; vsgrasp-viewer.
# No MuJoCo unless built with the simulation (live `sim` source).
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
# The live simulated source only with the simulation; files and OpenNI2 always.
if(VSGRASP_WITH_SIM)
  target_link_libraries(vsgrasp_viewer PRIVATE vsgrasp_sim)
  target_compile_definitions(vsgrasp_viewer PRIVATE VSGRASP_WITH_SIM=1)
else()
  target_compile_definitions(vsgrasp_viewer PRIVATE VSGRASP_WITH_SIM=0)
endif()
vsgrasp_install_library(vsgrasp_viewer)

add_executable(vsgrasp-viewer app/main.cpp)
target_link_libraries(vsgrasp-viewer PRIVATE vsgrasp_viewer CLI11::CLI11)
vsgrasp_reads_bags(vsgrasp-viewer)
vsgrasp_install_program(vsgrasp-viewer)
