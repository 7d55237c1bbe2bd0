#pragma once
// PCL's own segmentations for table-top objects, the peers that
// `vsgrasp bench segment` runs on the same frames:
// - organised: integral-image normals, multi-plane segmentation, then
//   Euclidean clustering of what is not a plane;
// - LCCP: supervoxels (SupervoxelClustering) merged into locally convex
//   segments (LCCPSegmentation).
#include <pcl/PointIndices.h>

#include <vector>

#include "vsgrasp/clouds/module_loader.h"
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
using PclPeerFn = decltype(&pclPeerSegment);

// Defaults of PCL's examples/segmentation/example_lccp_segmentation.cpp except
// the camera transform (on: the frames are single Kinect-style views, for which
// PCL documents it) and the small-segment merge (on: noise fragments).
struct LccpPeerParams {
  float voxel_resolution_m = 0.0075f;
  float seed_resolution_m = 0.03f;
  float color_importance = 0.0f;
  float spatial_importance = 1.0f;
  float normal_importance = 4.0f;
  bool use_single_camera_transform = true;
  float concavity_tolerance_deg = 10.0f;
  float smoothness_threshold = 0.1f;          // [0, 1], 1 = no smoothness check
  unsigned min_segment_size_supervoxels = 3;  // smaller segments merge into their largest neighbour
  unsigned k_factor = 0;                      // 0: plain (not extended) convexity
  bool sanity_check = false;
};

// LCCP segments (organised point indices), the table included: each finite
// input point takes the segment of the supervoxel that owns its voxel
// (SupervoxelClustering::getLabeledCloud looks the voxel up with the same
// camera transform as the voxelisation, then LCCPSegmentation::relabelCloud),
// so indices are pixels of `cloud` as for the other methods. Points of voxels
// no supervoxel owns (label 0) belong to no segment.
std::vector<pcl::PointIndices> lccpPeerSegment(const Cloud::ConstPtr& cloud, const LccpPeerParams& p);
using LccpPeerFn = decltype(&lccpPeerSegment);

// The peers are built into the module vsgrasp_pcl_peer.so (pcl_peer.cpp), so
// that only `bench segment` pays for loading pcl_features/pcl_segmentation
// (see module_loader.h); the vsgrasp executable does not link them.
struct PclPeerApi {
  PclPeerFn organised;
  LccpPeerFn lccp;
};

inline const PclPeerApi& pclPeers() { return moduleApi<PclPeerApi>("vsgrasp_pcl_peer.so", "vsgrasp_pcl_peer_api"); }

}  // namespace vsgrasp::cli
