#pragma once
// Depth noise of a frame, estimated from the frame itself, so that the edge
// thresholds follow the sensor instead of being tuned to one.
//
// Every triangulating depth sensor — structured light (Kinect v1, Xtion) and
// active or passive stereo (RealSense D4xx, textured stereo rigs) — has depth
// noise growing with z^2 (sigma_z = z^2 sigma_disparity / (f b)). On smooth
// surfaces, mostly the supporting plane, the paper's second derivative D2 is
// pure noise: a plane's own D2 is 2 D1^2 / z, under 0.01 mm/px^2 at 1 m for
// any slope below 60 deg. So the robust spread of D2 measures the noise at
// exactly the scale the crease test acts on, whatever the sensor's noise
// correlation or quantisation is.
//
//   samples every stride px; D2 along rows and along columns from the depth
//   taps directly (z at +-k2 +-k1), skipping samples with a missing tap or a
//   depth jump among the taps (|D1| above the jump floor);
//   each value divided by (z / 1 m)^2; sigma = 1.4826 x the median absolute
//   deviation around the median of the pooled values — robust to the creases
//   and curved objects among the samples (up to half of them).
//
// Reported as sigma_d2 at 1 m (mm/px^2) and as the white depth noise that
// would give it (sigma_z = sigma_d2 / gain, gain the noise gain of the two
// kernels), per depth bin as well. With fewer than min_samples usable
// samples (no supporting plane in view) the estimate is invalid and says why.
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace vsgrasp {

struct DepthNoiseParams {
  int stride_px = 8;       // sample spacing along rows and columns
  int min_samples = 2000;  // fewer usable samples: no estimate
  void validate() const;
};

struct DepthNoiseBin {
  double z_m = 0;  // bin centre
  int samples = 0;
  double sigma_d2_mm_px2 = 0;  // at the bin's depth (not normalised)
};

struct DepthNoiseEstimate {
  bool valid = false;
  std::string reason;               // why not valid
  int samples = 0;                  // usable D2 values (rows and columns)
  double sigma_d2_mm_px2 = 0;       // robust std of D2, normalised to 1 m
  double sigma_z_mm = 0;            // white depth noise at 1 m that gives it
  std::vector<DepthNoiseBin> bins;  // 0.25 m bins with >= 100 samples
};

// Noise gain of D2 = K(k2) * K(k1) / (4 k1 k2) on white depth noise of unit
// std (in px^-2): sigma_d2 = gain * sigma_z. 1 / (2 k1 k2) when k2 != k1.
double secondDerivativeNoiseGain(int k1_px, int k2_px);

// depth_m: CV_32FC1 metres, NaN = missing. jump_floor_mm_px_at_1m: samples
// whose first-derivative taps differ by more than this x (z / 1 m)^2 straddle
// a jump and are skipped.
DepthNoiseEstimate estimateDepthNoise(const cv::Mat& depth_m, int k1_px, int k2_px, double jump_floor_mm_px_at_1m,
                                      const DepthNoiseParams& params);

}  // namespace vsgrasp
