#pragma once
// The stages of computeDepthEdges (depth_edges.h says what each computes and
// why), in the paper's order (§III). Internal to vsgrasp_perception; declared
// here so that the tests can drive each stage on small images.
#include <opencv2/core.hpp>

#include "vsgrasp/perception/depth_edges.h"

namespace vsgrasp::depth_edge_stages {

// A jump threshold at the nearer tap's depth z (m): scale x z^2 + offset
// (DepthScaled: scale = t1, offset = 0; Fixed: scale = 0, offset = t1), mm/px.
struct JumpThreshold {
  float scale = 0.0f;
  float offset = 0.0f;
};

// The crease thresholds, mm/px^2: D2 > convex or D2 < -concave, both x z^2
// when depth_scaled.
struct CreaseThresholds {
  float convex = 0.0f;
  float concave = 0.0f;
  bool depth_scaled = false;
};

// First derivatives with K_h(k1) and K_v(k1): d1_h, d1_v (mm/px, NaN where a
// tap leaves the image or is missing), valid (255 where depth is finite and
// > 0) and the jump edges |D1| > threshold per direction (jump_h, jump_v) and
// together (jump_edges). depth_m: CV_32FC1 metres.
void firstDerivativesAndJumps(const cv::Mat& depth_m, int k1, JumpThreshold jump, DepthEdgeImages& out);

// Second derivatives with K_h(k2) on d1_h and K_v(k2) on d1_v, mm/px^2.
void secondDerivatives(const cv::Mat& d1_h, const cv::Mat& d1_v, int k2, cv::Mat& d2_h, cv::Mat& d2_v);

// The masks of the second derivative: D2 at u sees a jump when one of its
// first-derivative taps u +- k2 lies on a jump edge of the same direction, so
// the mask is the jump edges of each direction dilated along that direction by
// `reach` px (k2 + margin) on each side.
void jumpMasks(const cv::Mat& jump_h, const cv::Mat& jump_v, int reach, cv::Mat& mask_h, cv::Mat& mask_v);

// The masked second derivative thresholded, in place: on entry crease_h and
// crease_v hold the masks, on return the crease edges of each direction
// (255 where D2 passes a threshold outside the mask).
void maskedCreases(const cv::Mat& depth_m, const cv::Mat& d2_h, const cv::Mat& d2_v, CreaseThresholds t,
                   cv::Mat& crease_h, cv::Mat& crease_v);

// secondDerivatives and maskedCreases in one pass over the rows (the same
// output; computeDepthEdges uses it): on entry crease_h and crease_v hold the
// jump masks.
void secondDerivativesAndCreases(const cv::Mat& depth_m, const cv::Mat& d1_h, const cv::Mat& d1_v, int k2,
                                 CreaseThresholds t, cv::Mat& d2_h, cv::Mat& d2_v, cv::Mat& crease_h,
                                 cv::Mat& crease_v);

// Erosion of each direction's creases along that direction by a line of
// `size` px (odd; 1 = none): it thins the response band and removes isolated
// noise without cutting the crease line across.
void erodeCreases(int size, cv::Mat& crease_h, cv::Mat& crease_v);

// contours = jump | crease, and their dilation by a `size` px square (odd;
// 1 = a copy).
void contoursAndDilation(const cv::Mat& jump_edges, const cv::Mat& crease_edges, int size, cv::Mat& contours,
                         cv::Mat& dilated_contours);

}  // namespace vsgrasp::depth_edge_stages
