# vsgrasp_perception: ROIs from depth edges (§III); SURF, database and
# filters join here. Depends on vsgrasp_clouds only.
add_library(vsgrasp_perception
  src/depth_edges.cpp
  src/depth_noise.cpp
  src/superpixels.cpp
  src/support_plane.cpp
  src/roi_shape.cpp
  src/roi_extractor.cpp
  src/part_merge.cpp
  src/junction_split.cpp
  src/region_support.cpp
  src/segmentation_debug.cpp
  src/surf.cpp
  src/features.cpp
  src/feature_matcher.cpp
  src/reference_database.cpp
  src/position_filter.cpp
  src/object_detector.cpp
  src/gripper_tracker.cpp
)
target_include_directories(vsgrasp_perception PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_perception PUBLIC vsgrasp_clouds ${PCL_FILTERS_LIBRARIES} opencv_imgproc opencv_features2d opencv_calib3d opencv_flann)
vsgrasp_install_library(vsgrasp_perception)
