#pragma once
// What an Asus Xtion PRO LIVE does to a perfect depth image:
//  - range: nothing nearer than min_range_m or farther than max_range_m;
//  - disparity quantisation: depth comes from a disparity measured in steps
//    of 1/subpixel px, d = f b / z, so z is quantised more coarsely far away;
//  - noise growing with z^2: sigma_z = noise_coeff * z^2 in total (Khoshelham
//    and Elberink 2012: 1.425e-3 m^-1), the quantisation's share included;
//  - projector shadow: surfaces the projector, baseline_m to the side of the
//    IR camera, cannot see (beside occluding edges) get no depth.
#include <opencv2/core.hpp>
#include <random>

#include "vsgrasp/clouds/camera.h"

namespace vsgrasp {

class ConfigNode;

struct DepthSensorParams {
  double min_range_m = 0.5, max_range_m = 3.5;
  double baseline_m = 0.075;      // IR projector to IR camera
  double subpixel = 8.0;          // disparity steps per pixel
  double noise_coeff = 1.425e-3;  // sigma_z = noise_coeff * z^2, 1/m
  bool shadows = true;
  bool quantise = true;
  void validate() const;
};
DepthSensorParams parseDepthSensorParams(const ConfigNode& section);

// depth_m: CV_32FC1 metres (NaN = nothing), modified in place.
void applyDepthSensorModel(cv::Mat& depth_m, const PinholeIntrinsics& k, const DepthSensorParams& p,
                           std::mt19937_64& rng);

}  // namespace vsgrasp
