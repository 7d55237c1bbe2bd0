#pragma once
// Recovers pinhole intrinsics from an organised XYZ grid: least squares of
// u = fx * x/z + cx and v = fy * y/z + cy over all valid points. This header
// takes a plain CV_32FC3 image of points, for readers of cloud formats other
// than PCL's (ROS bags) that need no PCL types; intrinsics_estimation.h
// takes a PCL cloud.
#include <opencv2/core.hpp>
#include <string>

#include "vsgrasp/clouds/camera.h"

namespace vsgrasp {

struct IntrinsicsEstimate {
  PinholeIntrinsics intrinsics;
  double rms_u_px = 0.0, rms_v_px = 0.0;  // fit residuals
  std::size_t points_used = 0;
};

// `xyz`: CV_32FC3, metres in the optical frame, one point per pixel, NaN =
// missing. Throws vsgrasp::Error naming `what` as estimateIntrinsics(Cloud) does.
IntrinsicsEstimate estimateIntrinsics(const cv::Mat& xyz, const std::string& what);

}  // namespace vsgrasp
