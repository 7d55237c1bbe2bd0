#pragma once
// One registered RGB-D frame: the unit every source produces and every
// perception stage consumes.
//
// Conventions (fixed for the whole project):
//  - color: CV_8UC3, BGR (OpenCV order), registered to depth.
//  - depth: CV_32FC1, metres along the optical axis; missing depth is NaN
//    (never 0), the same convention as PCL's organised clouds.
//  - stamp_s: seconds (sensor or simulation clock).
//  - T_base_camera: pose of the camera optical frame in the robot base frame,
//    as known when the frame was taken (pan-tilt readings included).
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>

#include "vsgrasp/clouds/camera.h"

namespace vsgrasp {

struct RgbdFrame {
  cv::Mat color;  // CV_8UC3 BGR
  cv::Mat depth;  // CV_32FC1 metres, NaN = missing
  double stamp_s = 0.0;
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  // False when the source does not know where the camera is (most recorded
  // datasets): then T_base_camera is identity and "up" is unknown.
  bool pose_known = false;
  std::string frame_id = "camera_rgb_optical_frame";

  int width() const { return depth.cols; }
  int height() const { return depth.rows; }
};

// Checks types, sizes and intrinsics agree; throws vsgrasp::Error naming `what`.
void validateFrame(const RgbdFrame& frame, const std::string& what);

// Makes a frame of the given size filled with missing depth and black colour.
RgbdFrame makeEmptyFrame(const PinholeIntrinsics& k);

// Summary of a frame's depth, as printed by `vsgrasp info`.
struct DepthStats {
  int width = 0, height = 0;
  std::size_t valid = 0;  // pixels with finite depth > 0
  double valid_fraction = 0.0;
  double min_m = 0.0, median_m = 0.0, max_m = 0.0;  // NaN when no valid pixel
};
DepthStats depthStats(const cv::Mat& depth);

}  // namespace vsgrasp
