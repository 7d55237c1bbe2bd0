#pragma once
// Test frames with the depth noise of a triangulating sensor.
#include <opencv2/core.hpp>

#include "vsgrasp/clouds/rgbd_frame.h"

namespace vsgrasp::test {

// A frame with Gaussian depth noise sigma_z = sigma_1m (z / 1 m)^2 (the
// triangulation law), from a fixed seed.
inline RgbdFrame withNoise(RgbdFrame f, double sigma_1m_m, unsigned seed) {
  cv::RNG rng(seed);
  for (int v = 0; v < f.depth.rows; ++v)
    for (int u = 0; u < f.depth.cols; ++u) {
      float& z = f.depth.at<float>(v, u);
      if (std::isfinite(z)) z += float(rng.gaussian(sigma_1m_m * z * z));
    }
  return f;
}

}  // namespace vsgrasp::test
