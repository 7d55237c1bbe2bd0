#pragma once
// The stages of splitSupportPlanes (support_plane.h says what they do and
// why): the large superpixels, an even subsample of each, its plane (RANSAC,
// then least squares on the inliers), the pixels in front of the plane and
// their depth-continuous components as new superpixels. Internal to
// vsgrasp_perception; declared here so that the tests can drive each stage.
#include <Eigen/Core>
#include <algorithm>
#include <opencv2/core.hpp>
#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/perception/depth_edges.h"
#include "vsgrasp/perception/superpixels.h"

namespace vsgrasp::support_plane_stages {

struct Plane {
  Eigen::Vector3f n = Eigen::Vector3f::UnitZ();  // unit, towards the camera
  float d = 0;                                   // n . x + d = signed distance
};

// The allowed distance from the plane at depth z (m): max(min_m, noise_m_at_1m z^2).
struct Tolerance {
  float min_m, noise_m_at_1m;
  float at(float z) const { return std::max(min_m, noise_m_at_1m * z * z); }
};

// A region's pixels as row runs in raster order: a table of 10^5 pixels is a
// few hundred runs, read without a division per pixel.
struct Run {
  int row, begin, end;  // [begin, end) on `row`
};
using Region = std::vector<Run>;
std::size_t pixelCount(const Region& region);

// The labels of the superpixels larger than max_pixels, in label order, and
// their pixels (members[k] for labels[k]; members is reused).
std::vector<int> largeRegions(const Superpixels& sp, int max_pixels, std::vector<Region>& members);

// An even subsample of about 2000 of the region's pixels with finite depth
// (every stride-th pixel in raster order): their points and pixel indices.
void sampleRegion(const Cloud& cloud, const Region& region, std::vector<Eigen::Vector3f>& pts,
                  std::vector<int>& pixels);

// The plane of most points: the best of `iterations` RANSAC hypotheses
// (deterministic), refit by least squares on its inliers and oriented with
// the camera (origin) on its positive side; inliers: how many points lie
// within the tolerance of the hypothesis.
Plane fitSupportPlane(const std::vector<Eigen::Vector3f>& pts, const Tolerance& tol, int iterations,
                      std::size_t& inliers);

// Labels `cut` on the region's pixels more than the tolerance in front of the
// plane. On a pinhole grid the distance is z (a u + b v + c) + d, fitted on
// the samples (pts at pixels) and read from the depth image; otherwise from
// the cloud's points.
void markInFront(const Cloud& cloud, const cv::Mat& depth_m, const Region& region,
                 const std::vector<Eigen::Vector3f>& pts, const std::vector<int>& pixels, const Plane& plane,
                 const Tolerance& tol, int cut, int* labels);

// The 4-connected components of pixels labelled `cut` without a depth jump
// between neighbours (edges' jump step): those of at least min_pixels become
// new superpixels (sp.count, sp.pixel_count, taken from `label`'s count), the
// others go back to `label`. Returns how many became superpixels.
int splitCutComponents(const cv::Mat& depth_m, const Region& region, int cut, int label, int min_pixels,
                       const DepthEdgeParams& edges, Superpixels& sp);

}  // namespace vsgrasp::support_plane_stages
