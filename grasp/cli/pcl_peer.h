#pragma once
// PCL's own segmentations for table-top objects, the peers that
// `vsgrasp bench segment` runs on the same frames:
// - organised: integral-image normals, multi-plane segmentation, then
//   Euclidean clustering of what is not a plane;
// - LCCP: supervoxels (SupervoxelClustering) merged into locally convex
//   segments (LCCPSegmentation), with the parameters of PCL's LCCP example.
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

// The defaults of PCL's examples/segmentation/example_lccp_segmentation.cpp
// run without switches, field by field (its -v -s -c -z -n -tvoxel -ct -st
// -smooth -ec -sc). Where the peer differs from that example: it never reads
// normals from the input (the example uses a PCD's normal_x.. fields when
// present; our frames have none, so both let the supervoxels estimate them),
// it skips the example's optional supervoxel refinement (-refine, off by
// default), and points of label 0 (voxels no supervoxel owns) form no segment.
// The example calls setUseSingleCameraTransform(false) unless -tvoxel, which
// overrides PCL's own default for organised clouds; so does the peer.
struct LccpPeerParams {
  float voxel_resolution_m = 0.0075f;         // -v
  float seed_resolution_m = 0.03f;            // -s
  float color_importance = 0.0f;              // -c
  float spatial_importance = 1.0f;            // -z
  float normal_importance = 4.0f;             // -n
  bool use_single_camera_transform = false;   // -tvoxel
  float concavity_tolerance_deg = 10.0f;      // -ct
  float smoothness_threshold = 0.1f;          // -st, [0, 1], 1 = no smoothness check
  unsigned min_segment_size_supervoxels = 0;  // -smooth: smaller segments merge into their largest neighbour
  unsigned k_factor = 0;                      // -ec sets 1: extended convexity
  bool sanity_check = false;                  // -sc
};

// The example with -ec -sc -tvoxel -smooth 3: extended convexity (k_factor 1)
// and the sanity criterion, LCCP's two checks against noisy normals (Stein et
// al. 2014); the single-camera voxel transform, which PCL itself applies to
// organised clouds unless told otherwise and documents for single views; and
// segments of fewer than 3 supervoxels (depth-noise fragments) merged into
// their largest neighbour. Without -tvoxel -smooth 3 it finds fewer objects
// (mOSD learn0-44 recall 0.79 against 0.86): the strongest LCCP is the peer.
inline LccpPeerParams lccpExtendedParams() {
  LccpPeerParams p;
  p.k_factor = 1;
  p.sanity_check = true;
  p.use_single_camera_transform = true;
  p.min_segment_size_supervoxels = 3;
  return p;
}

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
