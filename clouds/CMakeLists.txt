# vsgrasp_clouds: RGB-D frames, organised clouds, dataset readers/writers,
# validated configuration. The bottom of the dependency graph.
add_library(vsgrasp_clouds
  src/atomic_file.cpp
  src/rgbd_frame.cpp
  src/organized_cloud.cpp
  src/pcd_io.cpp
  src/image_io.cpp
  src/tum.cpp
  src/frame_source.cpp
  src/intrinsics_estimation.cpp
  src/organise.cpp
  src/config.cpp
  src/catalog.cpp
  src/synthetic_scene.cpp
  src/module_loader.cpp
  src/heap_tuning.cpp
  src/crash_handler.cpp
  src/sensor_layouts.cpp
)
target_include_directories(vsgrasp_clouds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
# The whole PCL include set and definitions in this build; an installed
# consumer gets them from PCL's own targets (pcl_common, ...), found by the
# package config.
target_include_directories(vsgrasp_clouds SYSTEM PUBLIC "$<BUILD_INTERFACE:${PCL_INCLUDE_DIRS}>")
list(TRANSFORM PCL_DEFINITIONS REPLACE "^-D" "" OUTPUT_VARIABLE _pcl_defs)  # a genex keeps a -D prefix
target_compile_definitions(vsgrasp_clouds PUBLIC "$<BUILD_INTERFACE:${_pcl_defs}>")
# Debian's PCL 1.13 is built as C++14, where Eigen-aligned classes use their
# own operator new/delete; a C++17 user would switch to the standard aligned
# new and free PCL's objects with the wrong allocator (PCL pull request 5793
# sets this for PCL >= 1.14). PUBLIC: every user of our headers, installed
# consumers included, keeps Eigen's C++14 mechanism.
target_compile_definitions(vsgrasp_clouds PUBLIC EIGEN_HAS_CXX17_OVERALIGN=0)
target_compile_features(vsgrasp_clouds PUBLIC cxx_std_17)
if(VSGRASP_SANITIZE)  # instrumented static libraries need the sanitizer runtimes wherever they are linked
  target_link_options(vsgrasp_clouds INTERFACE -fsanitize=address,undefined)
endif()
# Only relative paths (scripts/cmake/VsgraspInstall.cmake): no source path in the binaries.
set_property(SOURCE src/config.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             VSGRASP_BIN_TO_CONFIG_DIR="${VSGRASP_BIN_TO_CONFIG_DIR}")
set_property(SOURCE src/module_loader.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             VSGRASP_BIN_TO_MODULE_DIR="${VSGRASP_BIN_TO_MODULE_DIR}")
target_link_libraries(vsgrasp_clouds
  PUBLIC ${PCL_COMMON_LIBRARIES} opencv_core opencv_imgproc Eigen3::Eigen
  PRIVATE ${PCL_IO_LIBRARIES} yaml-cpp ${CMAKE_DL_LIBS})
vsgrasp_install_library(vsgrasp_clouds)

# MODULE libraries (module_loader.h): loaded at run time from next to the
# executable, so they go to bin/ with the executables. -z defs: a symbol the
# module lacks fails the build, not the first dlopen().
function(vsgrasp_add_module name)
  add_library(${name} MODULE ${ARGN})
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_options(${name} PRIVATE -Wl,-z,defs)
  vsgrasp_install_module(${name})
endfunction()

# OpenCV's imgcodecs pulls in GDAL and ~120 libraries: only image reads and
# writes load it (image_io.cpp).
vsgrasp_add_module(vsgrasp_image_codecs modules/image_codecs_module.cpp)
target_link_libraries(vsgrasp_image_codecs PRIVATE opencv_core opencv_imgcodecs)
add_dependencies(vsgrasp_clouds vsgrasp_image_codecs)
