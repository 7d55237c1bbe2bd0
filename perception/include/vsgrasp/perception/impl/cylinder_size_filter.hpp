#pragma once
#include <pcl/common/point_tests.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/cylinder_size_filter.h"
#include "vsgrasp/perception/impl/filter_indices_check.hpp"

namespace vsgrasp {

template <typename PointT>
void CylinderSizeFilter<PointT>::setBounds(const SizeBounds& b) {
  auto check = [](double lo, double hi, const char* name) {
    if (!(lo >= 0.0) || !(hi >= lo))
      throw Error(std::string("CylinderSizeFilter: bounds ") + name + " must satisfy 0 <= min <= max, got [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
  };
  check(b.min_pixels, b.max_pixels, "pixels");
  check(b.min_width_m, b.max_width_m, "width_m");
  check(b.min_height_m, b.max_height_m, "height_m");
  bounds_ = b;
}

template <typename PointT>
void CylinderSizeFilter<PointT>::filter(std::vector<Roi>& rois) {
  rois.clear();
  if (!this->initCompute()) return;
  run(&rois);
  this->deinitCompute();
}

template <typename PointT>
void CylinderSizeFilter<PointT>::applyFilter(pcl::Indices& indices) {
  run(nullptr);
  const PointCloud& cloud = *this->input_;
  const bool negative = this->negative_, removed = this->extract_removed_indices_;
  indices.clear();
  this->removed_indices_->clear();
  for (const auto i : *this->indices_) {
    if (pcl::isFinite(cloud[i]) && bool(in_accepted_[i]) != negative)
      indices.push_back(i);
    else if (removed)
      this->removed_indices_->push_back(i);
  }
}

template <typename PointT>
void CylinderSizeFilter<PointT>::checkInput(const PointCloud& cloud) const {
  if (!clusters_) throw Error("CylinderSizeFilter: setClusters() was not called");
  if (!cloud.isOrganized()) throw Error("CylinderSizeFilter: input cloud must be organised (height > 1)");
  for (std::size_t c = 0; c < clusters_->size(); ++c)
    for (const auto i : (*clusters_)[c].indices)
      if (i < 0 || std::size_t(i) >= cloud.size())
        throw Error("CylinderSizeFilter: cluster " + std::to_string(c) + " holds index " + std::to_string(i) +
                    ", outside the cloud of " + std::to_string(cloud.size()) + " points");
}

template <typename PointT>
void CylinderSizeFilter<PointT>::run(std::vector<Roi>* rois) {
  const PointCloud& cloud = *this->input_;
  checkInput(cloud);
  // Points outside setIndices() do not count.
  const bool restricted = !this->fake_indices_;
  if (restricted) requireIndicesInCloud(*this->indices_, cloud.size(), "CylinderSizeFilter");
  allowed_.clear();
  if (restricted) {
    allowed_.assign(cloud.size(), 0);
    for (const auto i : *this->indices_) allowed_[i] = 1;
  }
  verdicts_.assign(clusters_->size(), RegionVerdict::TooFewPixels);
  shapes_.assign(clusters_->size(), RegionShape{});
  if (!rois) in_accepted_.assign(cloud.size(), 0);
  std::vector<Eigen::Vector3f> points;
  pcl::Indices own;  // the cluster within setIndices(), when restricted
  for (std::size_t c = 0; c < clusters_->size(); ++c) {
    const pcl::Indices* idx = &(*clusters_)[c].indices;
    if (restricted) {
      own.clear();
      for (const auto i : *idx)
        if (allowed_[i]) own.push_back(i);
      idx = &own;
    }
    verdicts_[c] = judge(cloud, *idx, shapes_[c], points);
    if (verdicts_[c] != RegionVerdict::Accepted) continue;
    if (rois)
      rois->push_back(makeRoi(cloud, int(c), *idx, shapes_[c]));
    else
      for (const auto i : *idx) in_accepted_[i] = 1;
  }
}

template <typename PointT>
RegionVerdict CylinderSizeFilter<PointT>::judge(const PointCloud& cloud, const pcl::Indices& idx, RegionShape& shape,
                                                std::vector<Eigen::Vector3f>& points) const {
  // Cheapest test first: the pixel count.
  const int n = int(idx.size());
  if (n < bounds_.min_pixels) return RegionVerdict::TooFewPixels;
  if (n > bounds_.max_pixels) return RegionVerdict::TooManyPixels;
  // Enough points with depth (counted until min_pixels are found: reading
  // every point of a large region costs more than the rest), then an even
  // subsample measured (percentile extents of a few thousand points are exact
  // to a fraction of a millimetre).
  int valid = 0;
  for (std::size_t k = 0; k < idx.size() && valid < bounds_.min_pixels; ++k) valid += std::isfinite(cloud[idx[k]].z);
  if (valid < bounds_.min_pixels) return RegionVerdict::TooFewPixels;
  points.clear();
  const std::size_t stride = std::max<std::size_t>(1, idx.size() / kShapeSamples);
  for (std::size_t k = 0; k < idx.size(); k += stride) {
    const PointT& p = cloud[idx[k]];
    if (std::isfinite(p.z)) points.emplace_back(p.x, p.y, p.z);
  }
  shape = measureShape(points, up_);
  if (shape.width_m < bounds_.min_width_m || shape.width_m > bounds_.max_width_m) return RegionVerdict::WrongWidth;
  if (shape.height_m < bounds_.min_height_m || shape.height_m > bounds_.max_height_m) return RegionVerdict::WrongHeight;
  return RegionVerdict::Accepted;
}

template <typename PointT>
Roi CylinderSizeFilter<PointT>::makeRoi(const PointCloud& cloud, int cluster, const pcl::Indices& idx,
                                        const RegionShape& s) const {
  const int w = int(cloud.width);
  Roi roi;
  roi.cluster = cluster;
  roi.indices = idx;
  // A region's indices come row by row: one division per row, not per pixel.
  int u0 = w, v0 = int(cloud.height), u1 = -1, v1 = -1;
  int row = 0, row_start = 0;
  for (const auto i : idx) {
    if (unsigned(int(i) - row_start) >= unsigned(w)) row = int(i) / w, row_start = row * w;
    const int u = int(i) - row_start;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, row), v1 = std::max(v1, row);
  }
  roi.bbox = cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  roi.mask = cv::Mat::zeros(roi.bbox.size(), CV_8UC1);
  uchar* mask = roi.mask.ptr<uchar>(0);  // continuous: bbox.width bytes a row
  row = 0, row_start = 0;
  for (const auto i : idx) {
    if (unsigned(int(i) - row_start) >= unsigned(w)) row = int(i) / w, row_start = row * w;
    mask[(row - v0) * roi.bbox.width + int(i) - row_start - u0] = 255;
  }
  roi.centroid = s.centroid;
  roi.axis = s.axis;
  roi.width_m = s.width_m;
  roi.height_m = s.height_m;
  roi.pixel_count = int(idx.size());
  return roi;
}

}  // namespace vsgrasp
