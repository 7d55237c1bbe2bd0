#include "vsgrasp/sim/depth_sensor_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void DepthSensorParams::validate() const {
  if (!(min_range_m >= 0 && max_range_m > min_range_m))
    throw Error("depth sensor: need 0 <= min_range_m < max_range_m");
  if (!(baseline_m > 0)) throw Error("depth sensor: baseline_m must be positive");
  if (!(subpixel >= 1)) throw Error("depth sensor: subpixel must be >= 1");
  if (!(noise_coeff >= 0)) throw Error("depth sensor: noise_coeff must be >= 0");
}

namespace {
// The fields every triangulating sensor model shares: working range, baseline
// and disparity steps per pixel, with the same bounds in both models.
void parseTriangulation(const ConfigNode& s, double& min_range_m, double& max_range_m, double& baseline_m,
                        double& subpixel) {
  min_range_m = s.number("min_range_m", 0.0, 100.0);
  max_range_m = s.number("max_range_m", 0.0, 100.0);
  if (max_range_m <= min_range_m) s.fail("max_range_m", "must be greater than min_range_m");
  baseline_m = s.number("baseline_m", 0.001, 1.0);
  subpixel = s.number("subpixel", 1.0, 1024.0);
}
}  // namespace

DepthSensorParams parseDepthSensorParams(const ConfigNode& s) {
  DepthSensorParams p;
  parseTriangulation(s, p.min_range_m, p.max_range_m, p.baseline_m, p.subpixel);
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
        if (col < max_col - 0.5)
          z[u] = nan;
        else
          max_col = std::max(max_col, col);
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

const char* toString(DepthSensorKind k) {
  return k == DepthSensorKind::active_stereo ? "active_stereo" : "structured_light";
}

DepthSensorKind parseDepthSensorKind(const std::string& name) {
  if (name == "structured_light" || name == "xtion") return DepthSensorKind::structured_light;
  if (name == "active_stereo" || name == "d4xx") return DepthSensorKind::active_stereo;
  throw Error("unknown depth sensor model '" + name + "' (known: structured_light or xtion, active_stereo or d4xx)");
}

void ActiveStereoParams::validate() const {
  auto bad = [](const std::string& field, const std::string& problem) {
    throw Error("active stereo sensor: " + field + " " + problem);
  };
  if (!(min_range_m >= 0 && max_range_m > min_range_m))
    bad("min_range_m, max_range_m", "need 0 <= min_range_m < max_range_m");
  if (!(baseline_m > 0)) bad("baseline_m", "must be positive");
  if (!(subpixel >= 1)) bad("subpixel", "must be >= 1");
  if (!(disparity_noise_px >= 0)) bad("disparity_noise_px", "must be >= 0");
  if (!(low_texture_gain >= 1)) bad("low_texture_gain", "must be >= 1");
  if (!(texture_ref_grey_per_px > 0)) bad("texture_ref_grey_per_px", "must be positive");
  if (!(correlated_noise_px >= 0)) bad("correlated_noise_px", "must be >= 0");
  if (!(correlation_length_px >= 1)) bad("correlation_length_px", "must be >= 1");
  if (window_px < 1 || window_px > 31 || window_px % 2 == 0) bad("window_px", "must be odd, in [1, 31]");
  if (!(jump_disparity_px > 0)) bad("jump_disparity_px", "must be positive");
}

ActiveStereoParams parseActiveStereoParams(const ConfigNode& s) {
  ActiveStereoParams p;
  parseTriangulation(s, p.min_range_m, p.max_range_m, p.baseline_m, p.subpixel);
  p.disparity_noise_px = s.number("disparity_noise_px", 0.0, 10.0);
  p.low_texture_gain = s.number("low_texture_gain", 1.0, 100.0);
  p.texture_ref_grey_per_px = s.number("texture_ref_grey_per_px", 0.01, 255.0);
  p.correlated_noise_px = s.number("correlated_noise_px", 0.0, 10.0);
  p.correlation_length_px = s.number("correlation_length_px", 1.0, 1000.0);
  p.window_px = s.integer("window_px", 1, 31);
  if (p.window_px % 2 == 0) s.fail("window_px", "must be odd");
  p.jump_disparity_px = s.number("jump_disparity_px", 0.01, 100.0);
  p.holes = s.flag("holes");
  p.quantise = s.flag("quantise");
  s.rejectUnknownKeys();
  return p;
}

namespace {

// A smooth Gaussian random field of RMS `rms` and correlation length `length_px`,
// drawn at a coarser grid (a quarter of the length) and interpolated up: cheap.
cv::Mat correlatedField(cv::Size size, double rms, double length_px, std::mt19937_64& rng) {
  const double step = std::max(1.0, length_px / 4);
  const cv::Size coarse(int(std::ceil(size.width / step)) + 2, int(std::ceil(size.height / step)) + 2);
  cv::Mat f(coarse, CV_32FC1);
  std::normal_distribution<float> gauss(0.f, 1.f);
  for (int v = 0; v < f.rows; ++v)
    for (int u = 0; u < f.cols; ++u) f.at<float>(v, u) = gauss(rng);
  cv::GaussianBlur(f, f, cv::Size(), length_px / step, 0, cv::BORDER_REFLECT);
  cv::Mat up;
  cv::resize(f, up, cv::Size(int(coarse.width * step), int(coarse.height * step)), 0, 0, cv::INTER_LINEAR);
  up = up(cv::Rect(0, 0, size.width, size.height)).clone();
  cv::Scalar mean, sd;
  cv::meanStdDev(up, mean, sd);
  up = (up - mean[0]) * (sd[0] > 0 ? rms / sd[0] : 0.0);
  return up;
}

// sigma_d multiplier per pixel from the colour image's texture over the
// matching window: block matching's disparity variance falls with the
// window's gradient energy; the projected pattern bounds it on blank surfaces.
cv::Mat textureGain(const cv::Mat& bgr, const ActiveStereoParams& p) {
  cv::Mat grey, gx, gy, g2;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32FC1);
  cv::Sobel(grey, gx, CV_32FC1, 1, 0, 3, 1.0 / 8);  // grey levels per px
  cv::Sobel(grey, gy, CV_32FC1, 0, 1, 3, 1.0 / 8);
  g2 = gx.mul(gx) + gy.mul(gy);
  cv::boxFilter(g2, g2, CV_32FC1, cv::Size(p.window_px, p.window_px));
  cv::Mat e;
  cv::exp(g2 * (-1.0 / (p.texture_ref_grey_per_px * p.texture_ref_grey_per_px)), e);
  return 1.0 + (p.low_texture_gain - 1.0) * e;
}

}  // namespace

void applyActiveStereoModel(cv::Mat& depth, const cv::Mat& bgr, const PinholeIntrinsics& k, const ActiveStereoParams& p,
                            std::mt19937_64& rng) {
  p.validate();
  if (depth.type() != CV_32FC1) throw Error("active stereo sensor: depth must be CV_32FC1 metres");
  if (!bgr.empty() && (bgr.type() != CV_8UC3 || bgr.size() != depth.size()))
    throw Error("active stereo sensor: the colour image must be CV_8UC3 of the depth image's size");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double fb = k.fx * p.baseline_m;  // disparity (px) = fb / z
  const int W = depth.cols, H = depth.rows;
  // True disparity; 0 where nothing is hit (infinitely far).
  cv::Mat disp(H, W, CV_32FC1);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const float z = depth.at<float>(v, u);
      disp.at<float>(v, u) = std::isfinite(z) && z > 0 ? float(fb / z) : 0.f;
    }
  // Holes: a left-image point at column u is seen by the right camera at
  // u - d. Scanning right to left, a point whose right-image column lies right
  // of the smallest seen so far is hidden from the right camera by a nearer
  // surface (the band left of occluding edges); a column < 0 is off the
  // right image (the left border band).
  cv::Mat hole(H, W, CV_8UC1, cv::Scalar(0));
  if (p.holes)
    for (int v = 0; v < H; ++v) {
      const float* d = disp.ptr<float>(v);
      double min_col = std::numeric_limits<double>::infinity();
      for (int u = W - 1; u >= 0; --u) {
        if (d[u] <= 0) continue;
        const double col = u - d[u];
        if (col > min_col + 0.5 || col < -0.5)
          hole.at<uchar>(v, u) = 1;
        else
          min_col = std::min(min_col, col);
      }
    }
  // Edge fattening: a window reaching over a jump to a nearer surface takes
  // its disparity (a max filter of disparity = min filter of depth, applied
  // only where the window holds a jump, so planes keep their slope).
  if (p.fatteningBandPx() > 0) {
    cv::Mat dmax;
    const int w = 2 * p.fatteningBandPx() + 1;
    cv::dilate(disp, dmax, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(w, w)));
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u)
        if (dmax.at<float>(v, u) - disp.at<float>(v, u) > p.jump_disparity_px)
          disp.at<float>(v, u) = dmax.at<float>(v, u);
  }
  const cv::Mat gain = bgr.empty() ? cv::Mat() : textureGain(bgr, p);
  const cv::Mat wave = p.correlated_noise_px > 0
                           ? correlatedField(depth.size(), p.correlated_noise_px, p.correlation_length_px, rng)
                           : cv::Mat();
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int v = 0; v < H; ++v) {
    float* z = depth.ptr<float>(v);
    for (int u = 0; u < W; ++u) {
      double d = disp.at<float>(v, u);
      const double z0 = d > 0 ? fb / d : 0.0;
      if (d <= 0 || hole.at<uchar>(v, u) || z0 < p.min_range_m || z0 > p.max_range_m) {
        z[u] = nan;
        continue;
      }
      const double sigma = p.disparity_noise_px * (gain.empty() ? 1.0 : gain.at<float>(v, u));
      d += sigma * gauss(rng) + (wave.empty() ? 0.0 : wave.at<float>(v, u));
      if (p.quantise) d = std::round(d * p.subpixel) / p.subpixel;
      z[u] = d > 0 ? float(fb / d) : nan;
    }
  }
}

}  // namespace vsgrasp
