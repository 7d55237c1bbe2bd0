#pragma once
// Depth sensor models of the simulation: what a real sensor does to the
// renderer's perfect depth image. Two kinds (configs/sim.yaml sensor.model):
//
// structured_light: what an Asus Xtion PRO LIVE does to a perfect depth image:
//  - range: nothing nearer than min_range_m or farther than max_range_m;
//  - disparity quantisation: depth comes from a disparity measured in steps
//    of 1/subpixel px, d = f b / z, so z is quantised more coarsely far away;
//  - noise growing with z^2: sigma_z = noise_coeff * z^2 in total (Khoshelham
//    and Elberink 2012: 1.425e-3 m^-1), the quantisation's share included;
//  - projector shadow: surfaces the projector, baseline_m to the side of the
//    IR camera, cannot see (beside occluding edges) get no depth.
#include <opencv2/core.hpp>
#include <random>
#include <string>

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

// active_stereo: an Intel RealSense D4xx-like active stereo pair (D415/D435:
// two IR cameras baseline_m apart, a projected dot pattern adding texture).
// The depth image is the left (reference) camera's; the right camera sits
// baseline_m along +x. From first principles of block-matching stereo:
//  - disparity d = f b / z, measured in steps of 1/subpixel px;
//  - sub-pixel Gaussian disparity noise sigma_d (so sigma_z = z^2 sigma_d / (f b)),
//    larger on low-texture surfaces: sigma_d = disparity_noise_px *
//    (1 + (low_texture_gain - 1) exp(-(g / texture_ref)^2)), g the RMS grey-level
//    gradient of the colour image over the matching window;
//  - a spatially correlated disparity offset (smooth "waviness" of flat surfaces);
//  - edge fattening: a window straddling a depth jump matches the nearer
//    surface, so the foreground bleeds window_px / 2 px into the background;
//  - holes: pixels the right camera cannot see (left of occluding edges, a band
//    f b (1/z_near - 1/z_far) px wide, and the image's left border where the
//    match would fall off the right image) get no depth;
//  - range: nothing nearer than min_range_m or farther than max_range_m.
struct ActiveStereoParams {
  double min_range_m = 0.2, max_range_m = 4.0;
  double baseline_m = 0.050;             // left to right IR camera
  double subpixel = 32.0;                // disparity steps per pixel
  double disparity_noise_px = 0.08;      // RMS, on well-textured surfaces
  double low_texture_gain = 1.5;         // sigma_d multiplier on a textureless surface (>= 1)
  double texture_ref_grey_per_px = 6.0;  // RMS gradient (8-bit grey levels/px) counted as well textured
  double correlated_noise_px = 0.03;     // RMS of the smooth disparity offset
  double correlation_length_px = 24.0;   // its Gaussian correlation length
  int window_px = 7;                     // block-matching window (odd); edge fattening window_px / 2
  double jump_disparity_px = 1.0;        // disparity step that counts as a depth jump
  bool holes = true;                     // occlusion holes and the left border band
  bool quantise = true;
  void validate() const;
  int fatteningBandPx() const { return window_px / 2; }
};
ActiveStereoParams parseActiveStereoParams(const ConfigNode& section);

// depth_m as above; bgr: the registered colour image (CV_8UC3) for the
// texture-dependent noise, or empty (then every surface counts as well textured).
void applyActiveStereoModel(cv::Mat& depth_m, const cv::Mat& bgr, const PinholeIntrinsics& k,
                            const ActiveStereoParams& p, std::mt19937_64& rng);

// Which model a simulated camera applies.
enum class DepthSensorKind { structured_light, active_stereo };
const char* toString(DepthSensorKind kind);
// "structured_light" (or "xtion") | "active_stereo" (or "d4xx"); throws naming the known names.
DepthSensorKind parseDepthSensorKind(const std::string& name);

}  // namespace vsgrasp
