#pragma once
// Objects the edges did not cut off the table (not in the paper).
//
// The concave crease where an object stands on the table is the weakest edge
// in the scene: its second derivative grows with z while the noise grows with
// z^2, so beyond ~1.2 m (or on a noisy sensor) the bottom contour of an object
// does not close and the object leaks into the table's superpixel, which is
// far too large to be a candidate. But the table is a plane and the object is
// not on it. Each superpixel larger than the candidate bound is fitted with a
// plane (RANSAC on an even subsample, then least squares on its inliers);
// when most of it lies on that plane, its pixels more than
//   max(min_distance_m, noise_multiple x sigma_z(z))
// in front of the plane (on the camera's side: an object stands on, not
// under, its support) are cut out and their 4-connected, depth-continuous
// components (no jump between neighbours, as the superpixels) of at least
// min_pixels become superpixels of their own. sigma_z(z) is the frame's
// white-equivalent depth noise, growing as z^2.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/param_range.h"
#include "vsgrasp/perception/depth_edges.h"
#include "vsgrasp/perception/superpixels.h"

namespace vsgrasp {

struct SupportPlaneParams {
  bool enabled = true;
  double noise_multiple = 4.0;
  double min_distance_m = 0.008;
  double min_inlier_fraction = 0.5;  // of the region, for it to be a plane
  int iterations = 100;              // RANSAC hypotheses
  int min_pixels = 300;              // smallest component kept
  void validate() const;
  // The ranges validate() and the loader (perception.yaml roi.support_plane) check.
  static constexpr ParamRange kNoiseMultiple{0.1, 100}, kMinDistanceM{0, 1}, kMinInlierFraction{0.01, 1},
      kIterations{1, 100000};
};

// A large superpixel found planar: n . x + d is the signed distance of x
// (camera frame, m) from it, positive on the camera's side.
struct FoundPlane {
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // unit, towards the camera
  float d = 0;
  int pixels = 0;  // of its superpixel
};

struct SupportPlaneReport {
  int planes = 0;       // large superpixels found planar
  int cut_regions = 0;  // new superpixels cut out of them
  std::vector<FoundPlane> found;
};

// sigma_z_mm_at_1m: the frame's depth noise (white-equivalent, at 1 m);
// edges: the frame's resolved thresholds (their jump step). Changes `sp` in
// place: labels of cut-out pixels, count, pixel_count.
// depth_m: the cloud's z as an image (CV_32FC1 m, the ROI stage's depth).
SupportPlaneReport splitSupportPlanes(const Cloud& cloud, const cv::Mat& depth_m, int max_candidate_pixels,
                                      double sigma_z_mm_at_1m, const DepthEdgeParams& edges,
                                      const SupportPlaneParams& params, Superpixels& sp);

}  // namespace vsgrasp
