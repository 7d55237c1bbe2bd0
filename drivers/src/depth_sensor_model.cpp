#include "vsgrasp/drivers/depth_sensor_model.h"

#include <cmath>
#include <limits>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void DepthSensorParams::validate() const {
  if (!(min_range_m >= 0 && max_range_m > min_range_m)) throw Error("depth sensor: need 0 <= min_range_m < max_range_m");
  if (!(baseline_m > 0)) throw Error("depth sensor: baseline_m must be positive");
  if (!(subpixel >= 1)) throw Error("depth sensor: subpixel must be >= 1");
  if (!(noise_coeff >= 0)) throw Error("depth sensor: noise_coeff must be >= 0");
}

DepthSensorParams parseDepthSensorParams(const ConfigNode& s) {
  DepthSensorParams p;
  p.min_range_m = s.number("min_range_m", 0.0, 100.0);
  p.max_range_m = s.number("max_range_m", 0.0, 100.0);
  if (p.max_range_m <= p.min_range_m) s.fail("max_range_m", "must be greater than min_range_m");
  p.baseline_m = s.number("baseline_m", 0.001, 1.0);
  p.subpixel = s.number("subpixel", 1.0, 1024.0);
  p.noise_coeff = s.number("noise_coeff_per_m", 0.0, 1.0);
  p.shadows = s.flag("shadows");
  p.quantise = s.flag("quantise");
  s.rejectUnknownKeys();
  return p;
}

void applyDepthSensorModel(cv::Mat& depth, const PinholeIntrinsics& k, const DepthSensorParams& p,
                           std::mt19937_64& rng) {
  p.validate();
  if (depth.type() != CV_32FC1) throw Error("depth sensor: depth must be CV_32FC1 metres");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double fb = k.fx * p.baseline_m;  // disparity (px) = fb / z
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int v = 0; v < depth.rows; ++v) {
    float* z = depth.ptr<float>(v);
    // Projector shadow: the projector sits baseline_m to the left (-x) of the
    // camera, so a point at column u and depth z is at projector column
    // u + fb / z. Scanning left to right, a point whose projector column is
    // left of the largest seen so far is hidden from the projector by a
    // nearer surface: the shadow falls right of occluding edges.
    if (p.shadows) {
      double max_col = -std::numeric_limits<double>::infinity();
      for (int u = 0; u < depth.cols; ++u) {
        if (!std::isfinite(z[u])) continue;
        const double col = u + fb / z[u];
        if (col < max_col - 0.5) z[u] = nan;
        else max_col = std::max(max_col, col);
      }
    }
    for (int u = 0; u < depth.cols; ++u) {
      double d = z[u];
      if (!std::isfinite(d)) continue;
      if (d < p.min_range_m || d > p.max_range_m) {
        z[u] = nan;
        continue;
      }
      // The z^2 law is the total error of the sensor, quantisation included:
      // the Gaussian part makes up what the disparity step (uniform error,
      // step / sqrt(12)) does not already give.
      const double law = p.noise_coeff * d * d;
      const double step = p.quantise ? d * d / (fb * p.subpixel) : 0.0;
      d += std::sqrt(std::max(0.0, law * law - step * step / 12.0)) * gauss(rng);
      if (p.quantise) {
        const double disparity = std::round(fb / d * p.subpixel) / p.subpixel;
        d = disparity > 0 ? fb / disparity : std::numeric_limits<double>::quiet_NaN();
      }
      z[u] = float(d);
    }
  }
}

}  // namespace vsgrasp
