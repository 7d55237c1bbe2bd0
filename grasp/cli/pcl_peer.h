#pragma once
// PCL's own organised segmentation for table-top objects, the peer that
// `vsgrasp bench segment` runs on the same frames: integral-image normals,
// multi-plane segmentation, then Euclidean clustering of what is not a plane.
#include <pcl/PointIndices.h>

#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"

namespace vsgrasp::cli {

struct PclPeerParams {
  float normal_max_depth_change = 0.02f;  // m
  float normal_smoothing = 20.0f;
  unsigned plane_min_inliers = 10000;
  double plane_angular_threshold_rad = 2.0 * 3.14159265358979 / 180.0;
  double plane_distance_threshold_m = 0.02;
  float cluster_distance_threshold_m = 0.01;
  unsigned min_cluster_size = 300;
};

// Clusters (organised point indices) of everything that is not a large plane.
std::vector<pcl::PointIndices> pclPeerSegment(const Cloud::ConstPtr& cloud, const PclPeerParams& p);

}  // namespace vsgrasp::cli
