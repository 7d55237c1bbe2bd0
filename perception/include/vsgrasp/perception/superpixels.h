#pragma once
// Superpixels: connected regions of valid, non-contour pixels (the paper
// floods each one with OpenCV's floodFill; connected-component labelling
// gives the same regions in one pass).
//
// Optional edge-band restoration (not in the paper, off in its mode): the
// contour band eats k1 + dilation pixels into every object, which biases its
// metric width by a centimetre at 1 m. Each superpixel is grown back into the
// contour band it borders, up to `restore_band_px` steps, through valid
// pixels whose depth steps by less than the jump threshold: depth-continuous
// pixels are returned, and growth never crosses a depth jump.
#include <opencv2/core.hpp>
#include <vector>

#include "vsgrasp/perception/depth_edges.h"

namespace vsgrasp {

struct SuperpixelParams {
  int connectivity = 4;     // 4 or 8
  int restore_band_px = 0;  // 0 = paper behaviour
  void validate() const;
};

struct Superpixels {
  cv::Mat labels;  // CV_32SC1: 0 = none, 1..count
  int count = 0;
  std::vector<int> pixel_count;  // index = label (0 unused)
};

// `edges` from computeDepthEdges(depth_m, params, edges). The restoration
// uses params' jump threshold for its depth-continuity test.
// `out`'s buffers are reused when they are not shared.
void segmentSuperpixels(const cv::Mat& depth_m, const DepthEdgeImages& edges, const DepthEdgeParams& edge_params,
                        const SuperpixelParams& params, Superpixels& out);
inline Superpixels segmentSuperpixels(const cv::Mat& depth_m, const DepthEdgeImages& edges,
                                      const DepthEdgeParams& edge_params, const SuperpixelParams& params) {
  Superpixels sp;
  segmentSuperpixels(depth_m, edges, edge_params, params, sp);
  return sp;
}

}  // namespace vsgrasp
