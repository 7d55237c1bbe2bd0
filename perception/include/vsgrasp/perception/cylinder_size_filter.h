#pragma once
// CylinderSizeFilter: keeps the superpixels (clusters of an organised cloud)
// whose pixel count and metric width/height fit the expected object — the
// paper's size filter. filter(rois) returns the accepted regions with their
// shape; filter(indices) the union of their points (setNegative: the rest).
#include <pcl/PointIndices.h>
#include <pcl/filters/filter_indices.h>

#include <optional>
#include <vector>

#include "vsgrasp/perception/roi.h"

namespace vsgrasp {

struct SizeBounds {
  int min_pixels = 300, max_pixels = 100000;
  double min_width_m = 0.0, max_width_m = 1.0;
  double min_height_m = 0.0, max_height_m = 1.0;
};

enum class RegionVerdict { Accepted, TooFewPixels, TooManyPixels, WrongWidth, WrongHeight };
const char* toString(RegionVerdict v);

template <typename PointT>
class CylinderSizeFilter : public pcl::FilterIndices<PointT> {
 public:
  using PointCloud = typename pcl::FilterIndices<PointT>::PointCloud;

  CylinderSizeFilter() { this->filter_name_ = "CylinderSizeFilter"; }

  void setClusters(const std::vector<pcl::PointIndices>& clusters) { clusters_ = &clusters; }
  // Throws vsgrasp::Error naming the bound when min > max or a value is negative.
  void setBounds(const SizeBounds& b);
  const SizeBounds& getBounds() const { return bounds_; }
  // "Up" in the camera frame (gravity); without it the axis is the points' principal direction.
  void setUpVector(const std::optional<Eigen::Vector3f>& up_in_camera) { up_ = up_in_camera; }

  // Accepted regions, in cluster order; masks and boxes in the cloud's pixel grid.
  void filter(std::vector<Roi>& rois);
  using pcl::FilterIndices<PointT>::filter;
  // One verdict per cluster of the last run.
  const std::vector<RegionVerdict>& getVerdicts() const { return verdicts_; }
  const std::vector<RegionShape>& getShapes() const { return shapes_; }

 protected:
  void applyFilter(pcl::Indices& indices) override;

 private:
  void run(std::vector<Roi>* rois);
  const std::vector<pcl::PointIndices>* clusters_ = nullptr;
  SizeBounds bounds_;
  std::optional<Eigen::Vector3f> up_;
  std::vector<RegionVerdict> verdicts_;
  std::vector<RegionShape> shapes_;
  std::vector<char> accepted_;
};

}  // namespace vsgrasp
