#include "vsgrasp/clouds/organized_cloud.h"

#include <cmath>
#include <limits>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
}

Cloud::Ptr frameToCloud(const RgbdFrame& frame) {
  validateFrame(frame, "frame");
  const PinholeIntrinsics& k = frame.intrinsics;
  auto cloud = std::make_shared<Cloud>(k.width, k.height);
  cloud->is_dense = false;
  cloud->header.frame_id = frame.frame_id;
  cloud->header.stamp = static_cast<std::uint64_t>(std::llround(frame.stamp_s * 1e6));
  const Eigen::Vector3d t = frame.T_base_camera.translation();
  cloud->sensor_origin_ = Eigen::Vector4f(float(t.x()), float(t.y()), float(t.z()), 0.f);
  cloud->sensor_orientation_ = Eigen::Quaternionf(frame.T_base_camera.rotation().cast<float>());
  const float inv_fx = float(1.0 / k.fx), inv_fy = float(1.0 / k.fy);
  const float cx = float(k.cx), cy = float(k.cy);
  for (int v = 0; v < k.height; ++v) {
    const float* d = frame.depth.ptr<float>(v);
    const cv::Vec3b* c = frame.color.empty() ? nullptr : frame.color.ptr<cv::Vec3b>(v);
    for (int u = 0; u < k.width; ++u) {
      PointT& p = (*cloud)[pixelToIndex(u, v, k.width)];
      const float z = d[u];
      if (std::isfinite(z) && z > 0.f) {
        p.x = (float(u) - cx) * z * inv_fx;
        p.y = (float(v) - cy) * z * inv_fy;
        p.z = z;
      } else {
        p.x = p.y = p.z = kNaN;
      }
      if (c) {
        p.b = c[u][0];
        p.g = c[u][1];
        p.r = c[u][2];
      } else {
        p.r = p.g = p.b = 0;
      }
      p.a = 255;
    }
  }
  return cloud;
}

void requireOrganized(const Cloud& cloud, const std::string& what) {
  if (!cloud.isOrganized() || cloud.width == 0)
    throw Error(what + ": an organised cloud (height > 1) is required, got " + std::to_string(cloud.width) + "x" +
                std::to_string(cloud.height) + " (" + std::to_string(cloud.size()) + " points)");
  if (std::size_t(cloud.width) * cloud.height != cloud.size())
    throw Error(what + ": width x height does not match the number of points");
}

RgbdFrame cloudToFrame(const Cloud& cloud, const PinholeIntrinsics& k, const std::string& what) {
  requireOrganized(cloud, what);
  validateIntrinsics(k, what);
  if (int(cloud.width) != k.width || int(cloud.height) != k.height)
    throw Error(what + ": cloud is " + std::to_string(cloud.width) + "x" + std::to_string(cloud.height) +
                " but the intrinsics are for " + std::to_string(k.width) + "x" + std::to_string(k.height));
  RgbdFrame f = makeEmptyFrame(k);
  f.stamp_s = double(cloud.header.stamp) * 1e-6;
  if (!cloud.header.frame_id.empty()) f.frame_id = cloud.header.frame_id;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = cloud.sensor_orientation_.normalized().toRotationMatrix().cast<double>();
  T.translation() = cloud.sensor_origin_.head<3>().cast<double>();
  f.T_base_camera = T;
  // PCD files without a VIEWPOINT line read back as identity.
  f.pose_known = !T.isApprox(Eigen::Isometry3d::Identity());
  for (int v = 0; v < k.height; ++v) {
    float* d = f.depth.ptr<float>(v);
    cv::Vec3b* c = f.color.ptr<cv::Vec3b>(v);
    for (int u = 0; u < k.width; ++u) {
      const PointT& p = cloud[pixelToIndex(u, v, k.width)];
      d[u] = (std::isfinite(p.z) && p.z > 0.f) ? p.z : kNaN;
      c[u] = cv::Vec3b(p.b, p.g, p.r);
    }
  }
  return f;
}

cv::Mat indicesToMask(const std::vector<int>& indices, int width, int height) {
  cv::Mat mask(height, width, CV_8UC1, cv::Scalar(0));
  const int n = width * height;
  for (int i : indices)
    if (i >= 0 && i < n) mask.data[i] = 255;
  return mask;
}

std::vector<int> maskToIndices(const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_8UC1);
  std::vector<int> out;
  for (int v = 0; v < mask.rows; ++v) {
    const unsigned char* m = mask.ptr<unsigned char>(v);
    for (int u = 0; u < mask.cols; ++u)
      if (m[u]) out.push_back(pixelToIndex(u, v, mask.cols));
  }
  return out;
}

}  // namespace vsgrasp
