#pragma once
#include <pcl/common/point_tests.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/finger_space_filter.h"
#include "vsgrasp/perception/impl/filter_indices_check.hpp"

namespace vsgrasp {

template <typename PointT>
void FingerSpaceFilter<PointT>::setSpace(const FingerGeometry& g, int finger) {
  space_ = fingerSpace(g, finger);
  space_set_ = true;
}

template <typename PointT>
void FingerSpaceFilter<PointT>::setMaxIntensity(int v) {
  if (v < 0 || v > 255) throw Error("FingerSpaceFilter: max intensity must be in [0, 255], got " + std::to_string(v));
  max_intensity_ = v;
}

template <typename PointT>
void FingerSpaceFilter<PointT>::applyFilter(pcl::Indices& indices) {
  indices.clear();
  if (!space_set_) throw Error("FingerSpaceFilter: setSpace() was not called");
  const PointCloud& cloud = *this->input_;
  if (!cloud.isOrganized()) throw Error("FingerSpaceFilter: input cloud must be organised (height > 1)");
  if (!intrinsics_.valid() || intrinsics_.width != int(cloud.width) || intrinsics_.height != int(cloud.height))
    throw Error("FingerSpaceFilter: intrinsics (" + std::to_string(intrinsics_.width) + "x" +
                std::to_string(intrinsics_.height) + ") do not match the cloud (" + std::to_string(cloud.width) + "x" +
                std::to_string(cloud.height) + ")");
  const bool restricted = !this->fake_indices_;
  if (restricted) requireIndicesInCloud(*this->indices_, cloud.size(), "FingerSpaceFilter");
  const int w = int(cloud.width), h = int(cloud.height);
  std::vector<cv::Point2f> hull;
  bool behind = false;
  const cv::Rect rect = projectSpace(w, h, hull, behind);
  if (debug_) {
    debug_->rectangle = rect;
    debug_->in_projection = cv::Mat::zeros(h, w, CV_8UC1);
    debug_->colour_match = cv::Mat::zeros(h, w, CV_8UC1);
    debug_->space_check = cv::Mat::zeros(h, w, CV_8UC3);
    debug_->filtered = cv::Mat::zeros(h, w, CV_8UC1);
  }
  // Points in G need one transform each: done last, on the few pixels left.
  // keep_ covers the rectangle only: no point outside it can pass.
  keep_.assign(std::size_t(rect.area()), 0);
  if (!rect.empty()) markFingerPixels(cloud, rect, hull, behind, restricted);
  collectIndices(cloud, rect, indices);
}

template <typename PointT>
cv::Rect FingerSpaceFilter<PointT>::projectSpace(int w, int h, std::vector<cv::Point2f>& hull, bool& behind) const {
  std::vector<cv::Point2f> projected;
  behind = false;
  for (const Eigen::Vector3d& c : space_.corners()) {
    const Eigen::Vector3d p = T_camera_gripper_ * c;
    if (p.z() < 0.05) behind = true;
    const Eigen::Vector2d uv = intrinsics_.project(p);
    projected.emplace_back(float(uv.x()), float(uv.y()));
  }
  hull.clear();
  if (behind) return cv::Rect(0, 0, w, h);
  cv::convexHull(projected, hull);
  return cv::boundingRect(hull) & cv::Rect(0, 0, w, h);
}

template <typename PointT>
void FingerSpaceFilter<PointT>::markFingerPixels(const PointCloud& cloud, const cv::Rect& rect,
                                                 const std::vector<cv::Point2f>& hull, bool behind, bool restricted) {
  const int w = int(cloud.width);
  // The polygon rasterised once over the rectangle (cheaper than a test per pixel).
  cv::Mat polygon(rect.size(), CV_8UC1, cv::Scalar(behind ? 255 : 0));
  if (!behind) {
    std::vector<cv::Point> poly;
    for (const auto& p : hull) poly.emplace_back(cvRound(p.x) - rect.x, cvRound(p.y) - rect.y);
    cv::fillConvexPoly(polygon, poly, cv::Scalar(255));
  }
  if (restricted) {
    allowed_.assign(cloud.size(), 0);
    for (const auto i : *this->indices_) allowed_[i] = 1;
  }
  const Eigen::Isometry3d T_gripper_camera = T_camera_gripper_.inverse();
  for (int v = rect.y; v < rect.y + rect.height; ++v) {
    for (int u = rect.x; u < rect.x + rect.width; ++u) {
      const int i = v * w + u;
      if (restricted && !allowed_[i]) continue;
      // 2. Inside the projected polygon.
      if (!polygon.at<uchar>(v - rect.y, u - rect.x)) continue;
      if (debug_) debug_->in_projection.at<uchar>(v, u) = 255;
      if (!darkAndInSpace(cloud[i], T_gripper_camera, u, v)) continue;
      keep_[(v - rect.y) * rect.width + (u - rect.x)] = 1;
      if (debug_) debug_->filtered.at<uchar>(v, u) = 255;
    }
  }
}

template <typename PointT>
bool FingerSpaceFilter<PointT>::darkAndInSpace(const PointT& pt, const Eigen::Isometry3d& T_gripper_camera, int u,
                                               int v) const {
  // 3. Colour: dark fingers.
  if (std::max({int(pt.r), int(pt.g), int(pt.b)}) > max_intensity_) return false;
  if (debug_) debug_->colour_match.at<uchar>(v, u) = 255;
  if (!pcl::isFinite(pt)) return false;
  // 4. The point in G inside E_i.
  const Eigen::Vector3d g = T_gripper_camera * Eigen::Vector3d(pt.x, pt.y, pt.z);
  const bool in_x = g.x() >= space_.min.x() && g.x() <= space_.max.x();
  const bool in_y = g.y() >= space_.min.y() && g.y() <= space_.max.y();
  const bool in_z = g.z() >= space_.min.z() && g.z() <= space_.max.z();
  if (debug_) debug_->space_check.at<cv::Vec3b>(v, u) = cv::Vec3b(in_x ? 255 : 0, in_y ? 255 : 0, in_z ? 255 : 0);
  return in_x && in_y && in_z;
}

template <typename PointT>
void FingerSpaceFilter<PointT>::collectIndices(const PointCloud& cloud, const cv::Rect& rect, pcl::Indices& indices) {
  const int w = int(cloud.width);
  const bool negative = this->negative_, removed = this->extract_removed_indices_;
  this->removed_indices_->clear();
  if (this->fake_indices_ && !negative && !removed) {
    // The detector's case: the rectangle's kept pixels are the answer, in index order.
    for (int v = rect.y; v < rect.y + rect.height; ++v)
      for (int u = rect.x; u < rect.x + rect.width; ++u)
        if (keep_[(v - rect.y) * rect.width + (u - rect.x)]) indices.push_back(v * w + u);
    return;
  }
  // Non-finite points never pass: negative returns the other finite ones.
  for (const auto i : *this->indices_) {
    const int u = int(i) % w, v = int(i) / w;
    const bool inside = rect.contains(cv::Point(u, v)) && keep_[(v - rect.y) * rect.width + (u - rect.x)];
    if (inside ? !negative : (negative && pcl::isFinite(cloud[i])))
      indices.push_back(i);
    else if (removed)
      this->removed_indices_->push_back(i);
  }
}

}  // namespace vsgrasp
