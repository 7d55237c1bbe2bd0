#include "vsgrasp/clouds/rgbd_frame.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

PinholeIntrinsics kinectDefaultIntrinsics() {
  PinholeIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 525.0;
  k.cx = 319.5;
  k.cy = 239.5;
  k.distortion_model = "none";
  return k;
}

void validateIntrinsics(const PinholeIntrinsics& k, const std::string& what) {
  std::ostringstream why;
  if (k.width <= 0 || k.height <= 0)
    why << "image size " << k.width << "x" << k.height << " is not positive";
  else if (!(k.fx > 0.0) || !(k.fy > 0.0) || !std::isfinite(k.fx) || !std::isfinite(k.fy))
    why << "focal lengths fx=" << k.fx << " fy=" << k.fy << " must be positive";
  else if (!std::isfinite(k.cx) || !std::isfinite(k.cy))
    why << "principal point is not finite";
  for (double d : k.distortion)
    if (!std::isfinite(d)) why << "distortion coefficient is not finite";
  if (!why.str().empty()) throw Error(what + ": invalid intrinsics: " + why.str());
}

void validateFrame(const RgbdFrame& f, const std::string& what) {
  if (f.depth.empty()) throw Error(what + ": frame has no depth image");
  if (f.depth.type() != CV_32FC1)
    throw Error(what + ": depth must be CV_32FC1 metres (got type " + std::to_string(f.depth.type()) + ")");
  if (!f.color.empty()) {
    if (f.color.type() != CV_8UC3)
      throw Error(what + ": colour must be CV_8UC3 BGR (got type " + std::to_string(f.color.type()) + ")");
    if (f.color.size() != f.depth.size())
      throw Error(what + ": colour is " + std::to_string(f.color.cols) + "x" + std::to_string(f.color.rows) +
                  " but depth is " + std::to_string(f.depth.cols) + "x" + std::to_string(f.depth.rows));
  }
  validateIntrinsics(f.intrinsics, what);
  if (f.intrinsics.width != f.depth.cols || f.intrinsics.height != f.depth.rows)
    throw Error(what + ": intrinsics are for " + std::to_string(f.intrinsics.width) + "x" +
                std::to_string(f.intrinsics.height) + " but the images are " + std::to_string(f.depth.cols) + "x" +
                std::to_string(f.depth.rows));
}

RgbdFrame makeEmptyFrame(const PinholeIntrinsics& k) {
  RgbdFrame f;
  f.intrinsics = k;
  f.depth = cv::Mat(k.height, k.width, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  f.color = cv::Mat(k.height, k.width, CV_8UC3, cv::Scalar(0, 0, 0));
  return f;
}

DepthStats depthStats(const cv::Mat& depth) {
  DepthStats s;
  s.width = depth.cols;
  s.height = depth.rows;
  std::vector<float> values;
  values.reserve(depth.total());
  for (int v = 0; v < depth.rows; ++v) {
    const float* row = depth.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u)
      if (std::isfinite(row[u]) && row[u] > 0.f) values.push_back(row[u]);
  }
  s.valid = values.size();
  s.valid_fraction = depth.total() ? double(values.size()) / double(depth.total()) : 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (values.empty()) {
    s.min_m = s.median_m = s.max_m = nan;
    return s;
  }
  auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  s.min_m = *lo;
  s.max_m = *hi;
  auto mid = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), mid, values.end());
  s.median_m = *mid;
  return s;
}

}  // namespace vsgrasp
