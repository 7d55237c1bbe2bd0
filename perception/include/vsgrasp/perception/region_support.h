#pragma once
// What each ROI stands on (not in the paper).
//
// A ROI is an object candidate on a support surface. Regions that stand on
// nothing — table legs and floor patches below the table's plane, pieces of
// a monitor or a plant hanging in the air behind it — are not candidates.
//
// The supporting plane is one of the large planar superpixels the
// support-plane split found (with the camera pose known, only those within
// max_plane_tilt of horizontal): the one most ROIs stand on (ties: the
// larger). Heights h = n . x + d are measured from it, positive on the
// camera's side. For each ROI, with bottom = its 0.5th-percentile height and
// tol = max(tolerance_m, noise_multiple x sigma_z(z)) at its median depth z:
// - bottom < -tol: below the supporting plane (kind `below`);
// - |bottom| <= tol: it stands on the plane (`plane`);
// - else its bottom band (the pixels within tol of its bottom) is probed in
//   the four image directions beyond the contour band (2 k1 + contour
//   dilation + probe_px px away): where a probe lands on the plane without a
//   depth jump, the contour band hid the ROI's foot and it stands on the
//   plane (`plane`); where probes land on
//   another candidate region whose top (98th-percentile height) reaches at
//   least up to the ROI's bottom - tol, the ROI stands or leans on that
//   region (`region`: a can on a box, a box leaning on a box); a region
//   lying flat (its thinnest direction within max_flat_tilt of up: a box lying
//   across another, its sides and so its bottom out of sight) probes its
//   whole border, and a candidate region lower than its bottom that it hides
//   there (farther at the border) is `region` too; where at
//   least min_hidden_fraction of the probes land on a nearer surface
//   standing above the plane, its bottom is hidden behind
//   something in front (`hidden`: an occluded object, kept; the table in
//   front of a region hanging above it is nearer too, but hides nothing
//   above the plane); otherwise it stands on nothing (`none`). Probes walk
//   over missing depth (a stereo sensor's shadows) and ending on it count
//   for nothing.
// Without a supporting plane in view every ROI is `unknown` and kept.
// `below` and `none` ROIs are dropped unless require_support is false.
#include <pcl/PointIndices.h>

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/param_range.h"
#include "vsgrasp/perception/cylinder_size_filter.h"
#include "vsgrasp/perception/depth_edges.h"
#include "vsgrasp/perception/roi.h"
#include "vsgrasp/perception/support_plane.h"

namespace vsgrasp {

struct RegionSupportParams {
  bool require_support = true;
  double tolerance_m = 0.02;
  double noise_multiple = 4.0;        // x sigma_z(z)
  double max_plane_tilt_rad = 0.349;  // 20 deg, with the camera pose known
  int probe_px = 4;
  double min_hidden_fraction = 0.5;  // of the bottom band's probes
  // A region lies flat when its thinnest direction is within this of up.
  double max_flat_tilt_rad = 0.7854;  // 45 deg
  void validate() const;
  // The ranges validate() and the loader (perception.yaml roi.support) check;
  // the tilts are written in degrees there.
  static constexpr ParamRange kToleranceM{0, 1}, kNoiseMultiple{0, 100}, kMaxPlaneTiltDeg{0, 90}, kProbePx{1, 64},
      kMinHiddenFraction{0, 1}, kMaxFlatTiltDeg{0, 90};
};

struct RegionSupportReport {
  bool plane_found = false;
  FoundPlane plane;         // the supporting plane, when found
  int below = 0, none = 0;  // ROIs found below the plane / standing on nothing (dropped unless not required)
};

// Sets each ROI's `support`; with require_support, moves the `below` and
// `none` ones from `rois` to `dropped` and sets their verdicts (indexed by
// Roi::cluster) to BelowSupport / NoSupport. `clusters`: every candidate
// region (the possible supporters); sigma_z_mm_at_1m: the frame's noise.
RegionSupportReport checkRegionSupport(const Cloud& cloud, const std::vector<pcl::PointIndices>& clusters,
                                       const std::vector<FoundPlane>& planes, const std::optional<Eigen::Vector3f>& up,
                                       double sigma_z_mm_at_1m, const DepthEdgeParams& edges,
                                       const RegionSupportParams& params, std::vector<Roi>& rois,
                                       std::vector<RegionVerdict>& verdicts, std::vector<Roi>& dropped);

}  // namespace vsgrasp
