#pragma once
// CylinderSizeFilter: keeps the superpixels (clusters of an organised cloud)
// whose pixel count and metric width/height fit the expected object — the
// paper's size filter. filter(rois) returns the accepted regions with their
// shape. As a pcl::FilterIndices (contract as pcl::PassThrough):
//   inside    = the finite points of the accepted clusters;
//   filter()  returns the inside points of setIndices(), in their order;
//   setNegative(true) returns the other finite points of setIndices() (in
//               rejected clusters or in none);
//   removed   = the rest of setIndices(): non-finite points are removed in
//               both modes, never returned (getRemovedIndices() when
//               constructed with extract_removed_indices = true);
//   setKeepOrganized(true) + filter(cloud): the input's size, removed points'
//               x, y, z set to the user filter value (NaN by default), points
//               outside setIndices() left as they are (as pcl::CropBox).
// Cluster points outside setIndices() do not exist for the filter: they are
// not counted, measured, nor part of a region (Roi::indices, pixel_count).
#include <pcl/PointIndices.h>
#include <pcl/filters/filter_indices.h>

#include <memory>
#include <optional>
#include <vector>

#include "vsgrasp/perception/roi.h"

namespace vsgrasp {

struct SizeBounds {
  int min_pixels = 300, max_pixels = 100000;
  double min_width_m = 0.0, max_width_m = 1.0;
  double min_height_m = 0.0, max_height_m = 1.0;
};

// NoSupport, BelowSupport: set by the support check after the size filter (region_support.h).
enum class RegionVerdict { Accepted, TooFewPixels, TooManyPixels, WrongWidth, WrongHeight, NoSupport, BelowSupport };
const char* toString(RegionVerdict v);

template <typename PointT>
class CylinderSizeFilter : public pcl::FilterIndices<PointT> {
 public:
  using PointCloud = typename pcl::FilterIndices<PointT>::PointCloud;
  using Ptr = std::shared_ptr<CylinderSizeFilter<PointT>>;
  using ConstPtr = std::shared_ptr<const CylinderSizeFilter<PointT>>;

  CylinderSizeFilter(bool extract_removed_indices = false) : pcl::FilterIndices<PointT>(extract_removed_indices) {
    this->filter_name_ = "CylinderSizeFilter";
  }

  // Kept by reference: the clusters must outlive filter(). Throws from
  // filter() when an index is outside the cloud.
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
  // The verdict on every cluster; accepted ones become ROIs (rois) or mark
  // in_accepted_ (rois == nullptr).
  void run(std::vector<Roi>* rois);
  // Throws when the clusters are not set, the cloud is not organised or a
  // cluster's index is outside it.
  void checkInput(const PointCloud& cloud) const;
  // The verdict on one cluster (its points within setIndices()); shape is
  // set once the cluster has enough valid points to be measured.
  RegionVerdict judge(const PointCloud& cloud, const pcl::Indices& idx, RegionShape& shape,
                      std::vector<Eigen::Vector3f>& points) const;
  Roi makeRoi(const PointCloud& cloud, int cluster, const pcl::Indices& idx, const RegionShape& shape) const;
  const std::vector<pcl::PointIndices>* clusters_ = nullptr;
  SizeBounds bounds_;
  std::optional<Eigen::Vector3f> up_;
  std::vector<RegionVerdict> verdicts_;
  std::vector<RegionShape> shapes_;
  std::vector<char> allowed_;      // per point: inside setIndices() (empty: all are)
  std::vector<char> in_accepted_;  // per point: in an accepted cluster
};

}  // namespace vsgrasp
