#pragma once
// Merging the parts of one object (not in the paper; off in its mode).
//
// Creases split an object into parts — a cylinder's side and its top, a
// box's faces, a bottle's body and shoulder — and each part alone is too
// small to be the object. Two superpixels are merged when they touch along at
// least `min_contact_px` pixel pairs facing each other across the contour
// band, their union does not exceed the upper size bounds, and (with
// `require_convex`) the connection is convex:
//
// Local convexity, judged per contact on the path between two patches, one
// inside each part: first on the depth profile along the path against the
// chord joining its ends — in front of it by more than chord_noise_multiple x
// the depth noise: convex (a box's edge, a bottle's shoulder); behind it:
// concave (an object on the table, a groove between stacked cans, whose
// sides are parallel); both, in front and then behind: a step, a nearer
// surface occluding a farther one by less than a jump (a can just in front of
// another, a mug's rim over its inside), which separates as a jump does
// (below); then, where the profile is within the noise, on the
// normals (Stein et al., "Object Partitioning using Local Convexity",
// CVPR 2014; PCL's LCCPSegmentation): where two surface patches with centres
// x1, x2 and outward normals n1, n2 meet, the connection is convex when
// (n1 - n2) . (x1 - x2) > 0 — the surfaces bend away from each other, as the
// faces of one solid do — and concave when < 0, as where an object stands on
// the table, a box sits on another, or two objects touch. Connections whose
// normals differ by less than `flat_angle` are flat (one surface with a
// spurious crease) and count as convex. Each contact pair is judged on the
// patches normal_span_px inside each part (normals from the organised cloud,
// central differences over +-normal_span_px within the same superpixel), and
// the pair of parts merges when at least `min_convex_fraction` of its judged
// contacts are convex (half the span for parts too thin for the whole; parts
// thinner still, a speckle fragment or a box's rounded edge, are judged on the
// depth profile alone from beyond them, where it is decisive; with fewer than
// 3 judged contacts there is no evidence of a concave connection and size
// alone decides). Across a depth jump there is no shared boundary to
// judge — an occluding edge, which separates objects — so parts merge across
// one only with `across_jumps` (a mug's rim over its inside), by size alone.
// Pairs are taken by decreasing contact length. The table never joins an
// object: the connection is concave and the union far too large.
#include <pcl/PointIndices.h>

#include <optional>
#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/param_range.h"
#include "vsgrasp/perception/cylinder_size_filter.h"
#include "vsgrasp/perception/depth_edges.h"
#include "vsgrasp/perception/superpixels.h"

namespace vsgrasp {

struct PartMergeParams {
  bool enabled = true;
  int min_contact_px = 8;
  // Also merge across depth jumps of at most max_gap_m (a mug's rim between
  // its outside and the inside seen over it; a lid's lip).
  bool across_jumps = false;
  double max_gap_m = 0.10;
  bool require_convex = true;      // false: merge by size alone (any connection)
  double flat_angle_rad = 0.1745;  // 10 deg
  int normal_span_px = 6;
  double min_convex_fraction = 0.5;
  double chord_noise_multiple = 3.0;
  void validate() const;
  // The ranges validate() and the loader (perception.yaml roi.part_merge) check; the
  // flat angle is written in degrees there.
  static constexpr ParamRange kMinContactPx{1, 100000}, kMaxGapM{0, 10}, kFlatAngleDeg{0, 85}, kNormalSpanPx{1, 32},
      kMinConvexFraction{0.01, 1}, kChordNoiseMultiple{0.1, 100};
};

// One cluster per merged group of at most bounds.max_pixels pixels, in order
// of the group's smallest label (larger superpixels — table, walls — are
// background and left out); `groups` (optional) receives the superpixel
// labels of each cluster.
std::vector<pcl::PointIndices> mergeParts(const Cloud& cloud, const cv::Mat& depth_m, const Superpixels& sp,
                                          const DepthEdgeParams& edge_params, const PartMergeParams& params,
                                          const SizeBounds& bounds, const std::optional<Eigen::Vector3f>& up,
                                          double sigma_z_mm_at_1m, std::vector<std::vector<int>>* groups = nullptr);

}  // namespace vsgrasp
