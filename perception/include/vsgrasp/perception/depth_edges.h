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
// and the depth gradient of a slanted plane. In `NoiseScaled` mode (default)
// the three thresholds at 1 m are set per frame from the frame's own depth
// noise (depth_noise.h), as multiples of it, never below geometric floors;
// see resolveThresholds().
//
// Missing depth (NaN) is never an edge and never part of a superpixel: any
// derivative with a NaN tap is NaN and fails every threshold, so holes create
// no edges around them, and the holes themselves are barriers that superpixels
// cannot leak through (see superpixels.h).
#include <opencv2/core.hpp>
#include <string>

#include "vsgrasp/perception/depth_noise.h"

namespace vsgrasp {

// Thresholds from the sensor's noise (NoiseScaled mode). With sigma the
// robust std of D2 at 1 m (mm/px^2, estimated on the frame, or the camera
// profile's nominal value when the frame has no supporting plane) and f the
// focal length in px, at 1 m and then x (z / 1 m)^2 as in DepthScaled:
//   jump    = max(1000 tan(max_surface_slant) / f,      jump_multiple x sigma_d1)
//   convex  = max((1000 / f)^2 / (1000 min_cylinder_radius), convex_multiple x sigma)
//   concave = max(2 (1000 tan(max_surface_slant) / f)^2 / 1000, concave_multiple x sigma)
// with sigma_d1 = sigma x sqrt(2)/(2 k1) / gain(k1, k2), the first
// derivative's noise for the white depth noise that gives sigma. The floors
// are geometry: a surface steeper than max_surface_slant to the image plane
// reads as a jump; a cylinder of radius r has D2 = (z/f)^2 / r, so thinner
// ones than min_cylinder_radius would break into crease stripes; a plane at
// the maximum slant has |D2| = 2 D1^2 / z.
struct NoiseScaling {
  double jump_multiple = 8.0;
  double convex_multiple = 6.0;
  double concave_multiple = 4.0;
  double max_surface_slant_rad = 1.257;  // 72 deg
  double min_cylinder_radius_m = 0.018;
  double profile_sigma_z_mm = 2.0;    // the camera profile's white-equivalent noise at 1 m (fallback)
  std::string profile = "kinect_v1";  // its name, for reports
  DepthNoiseParams estimation;
  void validate() const;
};

struct DepthEdgeParams {
  enum class Mode { Fixed, DepthScaled, NoiseScaled };
  int k1_px = 3;
  int k2_px = 6;
  Mode mode = Mode::DepthScaled;
  double jump_threshold_mm_px = 6.0;       // t1 (at 1 m in DepthScaled mode)
  double convex_threshold_mm_px2 = 0.20;   // t2, convex creases (at 1 m in DepthScaled mode)
  double concave_threshold_mm_px2 = 0.10;  // t2c, concave creases (at 1 m in DepthScaled mode)
  bool use_creases = true;                 // false: first derivative only
  int jump_mask_margin_px = 1;             // extra reach of the D2 mask beyond k2
  int crease_erosion_px = 3;               // square element size (odd), 1 = none
  int contour_dilation_px = 3;             // square element size (odd), 1 = none
  NoiseScaling noise;                      // NoiseScaled mode only

  // Throws vsgrasp::Error naming the parameter when a value is out of range.
  void validate() const;
  // The largest depth step between neighbouring pixels at depth z_m that is
  // not a jump, in metres (the jump threshold, scaled as the mode says).
  // NoiseScaled parameters must be resolved first (resolveThresholds).
  float jumpStepM(float z_m) const {
    const float t = float(jump_threshold_mm_px * 1e-3);
    return mode == Mode::Fixed ? t : t * z_m * z_m;
  }
};

// The thresholds a frame is processed with: NoiseScaled parameters become
// DepthScaled ones with the thresholds above (sigma_d2_mm_px2: the frame's
// noise at 1 m; focal_px: the camera's focal length); other modes are
// returned unchanged.
DepthEdgeParams resolveThresholds(const DepthEdgeParams& params, double sigma_d2_mm_px2, double focal_px);

// What a frame's thresholds were based on, for reports.
struct EdgeThresholdReport {
  DepthNoiseEstimate noise;    // the frame's estimate (NoiseScaled mode)
  bool from_profile = false;   // the estimate failed: the profile's nominal noise was used
  double sigma_d2_mm_px2 = 0;  // the noise used, at 1 m
  double focal_px = 0;
  DepthEdgeParams resolved;  // the thresholds applied
};

struct DepthEdgeImages {
  cv::Mat valid;               // CV_8UC1, 255 where depth is finite and > 0
  cv::Mat d1_h, d1_v;          // CV_32FC1, mm/px (NaN where undefined)
  cv::Mat d2_h, d2_v;          // CV_32FC1, mm/px^2
  cv::Mat jump_edges;          // CV_8UC1
  cv::Mat crease_edges;        // CV_8UC1, after masking and erosion
  cv::Mat contours;            // CV_8UC1, jump | crease ("detected contours")
  cv::Mat dilated_contours;    // CV_8UC1 ("contours after dilation")
  cv::Mat jump_h, jump_v;      // CV_8UC1, jump edges of each derivative direction
  cv::Mat crease_h, crease_v;  // CV_8UC1, crease edges of each derivative direction
};
// Passing the same DepthEdgeImages again reuses its buffers (no allocation,
// no page faults at 30 Hz); buffers still shared with a caller are replaced,
// never overwritten.

// depth_m: CV_32FC1 metres, NaN = missing. Throws vsgrasp::Error on a wrong
// type or unresolved NoiseScaled parameters.
void computeDepthEdges(const cv::Mat& depth_m, const DepthEdgeParams& params, DepthEdgeImages& out);

const char* toString(DepthEdgeParams::Mode mode);

}  // namespace vsgrasp

namespace vsgrasp {
// A frame's noise estimate and the thresholds it gives (NoiseScaled
// params; other modes: unchanged, no estimate): the profile's noise when the
// frame has too few smooth samples.
EdgeThresholdReport thresholdsForFrame(const cv::Mat& depth_m, double focal_px, const DepthEdgeParams& params);

// One line for people: the noise measured (or why the profile's was used)
// and the thresholds at 1 m.
std::string describe(const EdgeThresholdReport& report, DepthEdgeParams::Mode configured_mode);
}  // namespace vsgrasp
