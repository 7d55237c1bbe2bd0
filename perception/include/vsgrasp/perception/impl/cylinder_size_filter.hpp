#pragma once
#include <cmath>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/cylinder_size_filter.h"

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
  indices.clear();
  for (std::size_t c = 0; c < clusters_->size(); ++c)
    if (bool(accepted_[c]) != this->negative_)
      indices.insert(indices.end(), (*clusters_)[c].indices.begin(), (*clusters_)[c].indices.end());
}

template <typename PointT>
void CylinderSizeFilter<PointT>::run(std::vector<Roi>* rois) {
  if (!clusters_) throw Error("CylinderSizeFilter: setClusters() was not called");
  const PointCloud& cloud = *this->input_;
  if (!cloud.isOrganized()) throw Error("CylinderSizeFilter: input cloud must be organised (height > 1)");
  const int w = int(cloud.width);
  // Points outside setIndices() do not count.
  std::vector<char> allowed;
  if (this->indices_->size() != cloud.size()) {
    allowed.assign(cloud.size(), 0);
    for (const auto i : *this->indices_) allowed[i] = 1;
  }
  verdicts_.assign(clusters_->size(), RegionVerdict::TooFewPixels);
  shapes_.assign(clusters_->size(), RegionShape{});
  accepted_.assign(clusters_->size(), 0);
  std::vector<Eigen::Vector3f> points;
  for (std::size_t c = 0; c < clusters_->size(); ++c) {
    const auto& idx = (*clusters_)[c].indices;
    // Cheapest test first: the pixel count.
    const int n = int(idx.size());
    if (n < bounds_.min_pixels) continue;
    if (n > bounds_.max_pixels) {
      verdicts_[c] = RegionVerdict::TooManyPixels;
      continue;
    }
    // Count every point, measure an even subsample (percentile extents of a
    // few thousand points are exact to a fraction of a millimetre).
    points.clear();
    int valid = 0;
    const std::size_t stride = std::max<std::size_t>(1, idx.size() / kShapeSamples);
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const auto i = idx[k];
      if (!allowed.empty() && !allowed[i]) continue;
      const PointT& p = cloud[i];
      if (!std::isfinite(p.z)) continue;
      ++valid;
      if (k % stride == 0) points.emplace_back(p.x, p.y, p.z);
    }
    if (valid < bounds_.min_pixels) continue;
    const RegionShape s = measureShape(points, up_);
    shapes_[c] = s;
    if (s.width_m < bounds_.min_width_m || s.width_m > bounds_.max_width_m) {
      verdicts_[c] = RegionVerdict::WrongWidth;
      continue;
    }
    if (s.height_m < bounds_.min_height_m || s.height_m > bounds_.max_height_m) {
      verdicts_[c] = RegionVerdict::WrongHeight;
      continue;
    }
    verdicts_[c] = RegionVerdict::Accepted;
    accepted_[c] = 1;
    if (!rois) continue;
    Roi roi;
    roi.cluster = int(c);
    roi.indices = idx;
    int u0 = w, v0 = int(cloud.height), u1 = -1, v1 = -1;
    for (const auto i : idx) {
      const int u = int(i) % w, v = int(i) / w;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    roi.bbox = cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
    roi.mask = cv::Mat::zeros(roi.bbox.size(), CV_8UC1);
    for (const auto i : idx) roi.mask.at<uchar>(int(i) / w - v0, int(i) % w - u0) = 255;
    roi.centroid = s.centroid;
    roi.axis = s.axis;
    roi.width_m = s.width_m;
    roi.height_m = s.height_m;
    roi.pixel_count = n;
    rois->push_back(std::move(roi));
  }
}

}  // namespace vsgrasp
