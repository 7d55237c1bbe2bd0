#pragma once
// Merging the parts of one object (not in the paper; off in its mode).
//
// Creases split an object into parts — a cylinder's side and its top, a
// bowl's inside and outside — and each part alone is too small to be the
// object. Two superpixels are merged when they touch along at least
// `min_contact_px` depth-continuous pixel pairs (no depth jump between them:
// they meet at a crease; optionally also across a small jump) and their
// union does not exceed the upper size
// bounds. Pairs are taken by decreasing contact length. The table never joins
// an object: the union would be far too large.
#include <pcl/PointIndices.h>

#include <optional>
#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/perception/cylinder_size_filter.h"
#include "vsgrasp/perception/depth_edges.h"
#include "vsgrasp/perception/superpixels.h"

namespace vsgrasp {

struct PartMergeParams {
  bool enabled = true;
  int min_contact_px = 8;
  // Also merge across depth jumps of at most max_gap_m (a mug's rim between
  // its outside and the inside seen over it; a lid's lip).
  bool across_jumps = true;
  double max_gap_m = 0.10;
  void validate() const;
};

// One cluster per merged group of at most bounds.max_pixels pixels, in order
// of the group's smallest label (larger superpixels — table, walls — are
// background and left out); `groups` (optional) receives the superpixel
// labels of each cluster.
std::vector<pcl::PointIndices> mergeParts(const Cloud& cloud, const cv::Mat& depth_m, const Superpixels& sp,
                                          const DepthEdgeParams& edge_params, const PartMergeParams& params,
                                          const SizeBounds& bounds, const std::optional<Eigen::Vector3f>& up,
                                          std::vector<std::vector<int>>* groups = nullptr);

}  // namespace vsgrasp
