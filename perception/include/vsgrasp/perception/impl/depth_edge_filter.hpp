#pragma once
#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/depth_edge_filter.h"
#include "vsgrasp/perception/impl/filter_indices_check.hpp"

namespace vsgrasp {

template <typename PointT>
void DepthEdgeFilter<PointT>::setDerivativeSpans(int k1_px, int k2_px) {
  update([&](auto& p) {
    p.k1_px = k1_px;
    p.k2_px = k2_px;
  });
}

namespace depth_edge_filter_detail {

// PCL's 4D points (PCL_ADD_POINT4D): x, y, z, pad in data[0..3].
template <typename P, typename = void>
struct HasData4 : std::false_type {};
template <typename P>
struct HasData4<P, std::void_t<decltype(std::declval<const P&>().data[3])>>
    : std::bool_constant<sizeof(P) % (4 * sizeof(float)) == 0> {};

// d[i] = cloud[i].z. The copy reads every cache line of the cloud (32 bytes
// a point for XYZRGBA) and is bound by memory: for 4D points, four points'
// x, y, z, pad are loaded as a 4 x 4 block and transposed, a third faster
// than a load per point.
template <typename PointT>
void copyDepthTail(const pcl::PointCloud<PointT>& cloud, float* d, std::size_t i) {
  for (; i < cloud.size(); ++i) d[i] = cloud[i].z;
}

template <typename PointT>
void copyDepth(const pcl::PointCloud<PointT>& cloud, float* d) {
  const std::size_t n = cloud.size();
  std::size_t i = 0;
  if constexpr (HasData4<PointT>::value) {
    if (n < 4) return copyDepthTail(cloud, d, 0);
    constexpr std::size_t stride = sizeof(PointT) / sizeof(float);
    for (const float* p = cloud[0].data; i + 4 <= n; i += 4, p += 4 * stride) {
      cv::v_float32x4 a = cv::v_load(p), b = cv::v_load(p + stride), c = cv::v_load(p + 2 * stride),
                      e = cv::v_load(p + 3 * stride), x, y, z, pad;
      cv::v_transpose4x4(a, b, c, e, x, y, z, pad);
      cv::v_store(d + i, z);
    }
  }
  copyDepthTail(cloud, d, i);
}

}  // namespace depth_edge_filter_detail

template <typename PointT>
bool DepthEdgeFilter<PointT>::computeEdges() {
  if (!this->initCompute()) return false;
  computeImages();
  this->deinitCompute();
  return true;
}

template <typename PointT>
void DepthEdgeFilter<PointT>::computeImages() {
  const PointCloud& cloud = *this->input_;
  if (!cloud.isOrganized())
    throw Error("DepthEdgeFilter: input cloud must be organised (height > 1), got " + std::to_string(cloud.width) +
                "x" + std::to_string(cloud.height));
  const int w = int(cloud.width), h = int(cloud.height);
  if (depth_.u && depth_.u->refcount > 1) depth_.release();  // still held by a caller
  depth_.create(h, w, CV_32FC1);
  float* d = depth_.ptr<float>(0);
  if (this->fake_indices_) {
    depth_edge_filter_detail::copyDepth(cloud, d);  // NaN z marks missing points in organised clouds
  } else {
    requireIndicesInCloud(*this->indices_, cloud.size(), "DepthEdgeFilter");
    std::fill(d, d + w * h, std::numeric_limits<float>::quiet_NaN());
    for (const auto i : *this->indices_) d[i] = cloud[i].z;
  }
  if (params_.mode == DepthEdgeParams::Mode::NoiseScaled)
    report_ = thresholdsForFrame(depth_, focal_px_ > 0.0 ? focal_px_ : estimateFocalLength(cloud), params_);
  else
    report_ = EdgeThresholdReport{}, report_.resolved = params_;
  computeDepthEdges(depth_, report_.resolved, images_);
}

template <typename PointT>
double DepthEdgeFilter<PointT>::estimateFocalLength(const PointCloud& cloud) {
  // On an organised grid x = (u - cx) z / f, so f = 2k z / (x(u+k) - x(u-k))
  // for two points of nearly equal depth; the median of a sparse sample.
  const int w = int(cloud.width), h = int(cloud.height), k = 8;
  std::vector<float> f;
  for (int v = 0; v < h; v += 16)
    for (int u = k; u + k < w; u += 16) {
      const PointT &a = cloud[v * w + u - k], &b = cloud[v * w + u + k];
      if (!std::isfinite(a.z) || !std::isfinite(b.z) || std::abs(a.z - b.z) > 0.002f * a.z) continue;
      const float dx = b.x - a.x;
      if (dx > 1e-6f) f.push_back(2.0f * k * 0.5f * (a.z + b.z) / dx);
    }
  if (f.size() < 20)
    throw Error(
        "DepthEdgeFilter: cannot estimate the focal length from the cloud (too few valid points); "
        "set it with setFocalLength()");
  std::nth_element(f.begin(), f.begin() + f.size() / 2, f.end());
  return f[f.size() / 2];
}

template <typename PointT>
void DepthEdgeFilter<PointT>::applyFilter(pcl::Indices& indices) {
  computeImages();
  const uchar* contour = images_.dilated_contours.ptr<uchar>(0);
  const uchar* valid = images_.valid.ptr<uchar>(0);
  const bool negative = this->negative_, removed = this->extract_removed_indices_;
  indices.clear();
  this->removed_indices_->clear();
  for (const auto i : *this->indices_) {
    if (valid[i] && (contour[i] != 0) != negative)
      indices.push_back(i);
    else if (removed)
      this->removed_indices_->push_back(i);
  }
}

}  // namespace vsgrasp
