#pragma once
// A region of interest: one superpixel that passed the size filter.
#include <pcl/types.h>

#include <Eigen/Core>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace vsgrasp {

// What a ROI stands on (region_support.h).
enum class SupportKind { Unknown, Plane, Region, Hidden, None, Below };
const char* toString(SupportKind k);
struct RegionSupport {
  SupportKind kind = SupportKind::Unknown;
  int region = -1;  // kind Region: the supporting cluster's index in RoiResult::clusters
  float bottom_m =
      std::numeric_limits<float>::quiet_NaN();  // height of its bottom above the supporting plane (NaN: no plane)
};

struct Roi {
  int cluster = 0;                                     // its index in RoiResult::clusters
  cv::Rect bbox;                                       // px, in the frame
  cv::Mat mask;                                        // CV_8UC1 of bbox.size(), 255 inside the region
  pcl::Indices indices;                                // its points in the organised cloud (v * width + u)
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // camera frame, m
  Eigen::Vector3f axis = Eigen::Vector3f::UnitY();     // unit, camera frame: the cylinder axis estimate
  float width_m = 0.f;                                 // extent across the axis, seen from the camera
  float height_m = 0.f;                                // extent along the axis
  int pixel_count = 0;
  RegionSupport support;
};

// Metric size of a set of 3D points, robust to stray points: each extent spans
// the kExtentTailPercent-th to (100 - it)-th percentile of the points (2nd-98th).
constexpr std::size_t kExtentTailPercent = 2;
struct RegionShape {
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  Eigen::Vector3f axis = Eigen::Vector3f::UnitY();
  float width_m = 0.f, height_m = 0.f;
  int points = 0;
};

// How the axis is chosen: `up` (gravity, when the camera pose is known) or the
// principal direction of the points (PCA) when it is not.
// Callers measure large regions on an even subsample of this many points.
constexpr std::size_t kShapeSamples = 1024;
RegionShape measureShape(const std::vector<Eigen::Vector3f>& points, const std::optional<Eigen::Vector3f>& up);

}  // namespace vsgrasp
