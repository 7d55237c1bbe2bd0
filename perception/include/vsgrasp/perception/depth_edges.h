#pragma once
// Depth-edge detection of the paper's §III on a depth image (the engine behind
// DepthEdgeFilter; kept free of PCL so it compiles fast and can be tested on
// plain images).
//
// With z the depth in mm and K(k) = [-1, 0_(2k-1), 1] (centred anchor):
//   first derivative   D1 = (z * K(k1)) / (2 k1)            [mm/px]
//   second derivative  D2 = (D1 * K(k2)) / (2 k2)           [mm/px^2]
// computed along rows (K_h) and columns (K_v = K_h^T). Dividing by the tap
// distance keeps the values per pixel, so thresholds do not change with k.
//   jump edges    |D1| > t1(z)                              (depth jumps)
//   crease edges  erode(D2 > t2(z) or D2 < -t2c(z), and not dilate(jump))
//                                                           (orientation changes)
// per derivative direction, the erosion along that direction (a square
// element would cut crease lines that are noisy across their length).
// The paper thresholds |D2| (t2c = t2). We allow a lower threshold for the
// concave sign: a convex surface bulging towards the camera — the cylinders we
// look for — has D2 = z^2 / (f^2 r) > 0 everywhere, so t2 must stay above
// that; a concave crease — an object standing on the table, seen from above —
// has D2 < 0 and can be caught with a lower threshold without splitting
// curved objects.
// where the mask dilates the jump edges of each direction along that
// direction by k2 (+ a margin): exactly the pixels whose D2 taps see a jump.
// (A square mask would also cut creases where they meet a silhouette and
// leave gaps that let the table's superpixel leak into the object.)
//   contours      dilate(jump or crease)                    (closed contours)
// In `Fixed` mode t(z) = t (the paper's fixed thresholds); in `DepthScaled`
// mode t(z) = t * (z / 1 m)^2, following the z^2 growth of both RGB-D noise
// and the depth gradient of a slanted plane.
//
// Missing depth (NaN) is never an edge and never part of a superpixel: any
// derivative with a NaN tap is NaN and fails every threshold, so holes create
// no edges around them, and the holes themselves are barriers that superpixels
// cannot leak through (see superpixels.h).
#include <opencv2/core.hpp>
#include <string>

namespace vsgrasp {

struct DepthEdgeParams {
  enum class Mode { Fixed, DepthScaled };
  int k1_px = 3;
  int k2_px = 6;
  Mode mode = Mode::DepthScaled;
  double jump_threshold_mm_px = 6.0;     // t1 (at 1 m in DepthScaled mode)
  double convex_threshold_mm_px2 = 0.20; // t2, convex creases (at 1 m in DepthScaled mode)
  double concave_threshold_mm_px2 = 0.10; // t2c, concave creases (at 1 m in DepthScaled mode)
  bool use_creases = true;               // false: first derivative only
  int jump_mask_margin_px = 1;           // extra reach of the D2 mask beyond k2
  int crease_erosion_px = 3;             // square element size (odd), 1 = none
  int contour_dilation_px = 3;           // square element size (odd), 1 = none

  // Throws vsgrasp::Error naming the parameter when a value is out of range.
  void validate() const;
  // The largest depth step between neighbouring pixels at depth z_m that is
  // not a jump, in metres (the jump threshold, scaled as the mode says).
  float jumpStepM(float z_m) const {
    const float t = float(jump_threshold_mm_px * 1e-3);
    return mode == Mode::DepthScaled ? t * z_m * z_m : t;
  }
};

struct DepthEdgeImages {
  cv::Mat valid;              // CV_8UC1, 255 where depth is finite and > 0
  cv::Mat d1_h, d1_v;         // CV_32FC1, mm/px (NaN where undefined)
  cv::Mat d2_h, d2_v;         // CV_32FC1, mm/px^2
  cv::Mat jump_edges;         // CV_8UC1
  cv::Mat crease_edges;       // CV_8UC1, after masking and erosion
  cv::Mat contours;           // CV_8UC1, jump | crease ("detected contours")
  cv::Mat dilated_contours;   // CV_8UC1 ("contours after dilation")
  cv::Mat jump_h, jump_v;     // CV_8UC1, jump edges of each derivative direction
  cv::Mat crease_h, crease_v; // CV_8UC1, crease edges of each derivative direction
};
// Passing the same DepthEdgeImages again reuses its buffers (no allocation,
// no page faults at 30 Hz); buffers still shared with a caller are replaced,
// never overwritten.

// depth_m: CV_32FC1 metres, NaN = missing. Throws vsgrasp::Error on a wrong type.
void computeDepthEdges(const cv::Mat& depth_m, const DepthEdgeParams& params, DepthEdgeImages& out);

const char* toString(DepthEdgeParams::Mode mode);

}  // namespace vsgrasp
