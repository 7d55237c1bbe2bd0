#include "vsgrasp/perception/depth_edges.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void requireOddSize(int v, const char* name) {
  if (v < 1 || v % 2 == 0 || v > 63)
    throw Error(std::string("depth edges: parameter ") + name + " must be an odd size in [1, 63] px, got " +
                std::to_string(v));
}

// A buffer the caller still holds a reference to is let go, not overwritten.
void own(cv::Mat& m) {
  if (m.u && m.u->refcount > 1) m.release();
}

cv::Mat square(int size) { return cv::getStructuringElement(cv::MORPH_RECT, cv::Size(size, size)); }

// out(v, u) = (in(v, u + k) - in(v, u - k)) * scale; NaN where a tap is outside.
void diffRows(const cv::Mat& in, int k, float scale, cv::Mat& out) {
  out.create(in.size(), CV_32FC1);
  for (int v = 0; v < in.rows; ++v) {
    const float* a = in.ptr<float>(v);
    float* o = out.ptr<float>(v);
    const int lo = std::min(k, in.cols), hi = std::max(lo, in.cols - k);
    for (int u = 0; u < lo; ++u) o[u] = kNaN;
    for (int u = lo; u < hi; ++u) o[u] = (a[u + k] - a[u - k]) * scale;
    for (int u = hi; u < in.cols; ++u) o[u] = kNaN;
  }
}

void diffCols(const cv::Mat& in, int k, float scale, cv::Mat& out) {
  out.create(in.size(), CV_32FC1);
  for (int v = 0; v < in.rows; ++v) {
    float* o = out.ptr<float>(v);
    if (v < k || v + k >= in.rows) {
      for (int u = 0; u < in.cols; ++u) o[u] = kNaN;
      continue;
    }
    const float* up = in.ptr<float>(v - k);
    const float* dn = in.ptr<float>(v + k);
    for (int u = 0; u < in.cols; ++u) o[u] = (dn[u] - up[u]) * scale;
  }
}

}  // namespace

const char* toString(DepthEdgeParams::Mode mode) {
  return mode == DepthEdgeParams::Mode::Fixed ? "fixed" : "depth_scaled";
}

void DepthEdgeParams::validate() const {
  if (k1_px < 1 || k1_px > 50) throw Error("depth edges: parameter k1_px must be in [1, 50], got " + std::to_string(k1_px));
  if (k2_px < 1 || k2_px > 50) throw Error("depth edges: parameter k2_px must be in [1, 50], got " + std::to_string(k2_px));
  if (!(jump_threshold_mm_px > 0.0) || !std::isfinite(jump_threshold_mm_px))
    throw Error("depth edges: parameter jump_threshold_mm_px must be positive, got " + std::to_string(jump_threshold_mm_px));
  if (!(crease_threshold_mm_px2 > 0.0) || !std::isfinite(crease_threshold_mm_px2))
    throw Error("depth edges: parameter crease_threshold_mm_px2 must be positive, got " +
                std::to_string(crease_threshold_mm_px2));
  if (!(concave_threshold_mm_px2 > 0.0) || !std::isfinite(concave_threshold_mm_px2))
    throw Error("depth edges: parameter concave_threshold_mm_px2 must be positive, got " +
                std::to_string(concave_threshold_mm_px2));
  if (jump_mask_margin_px < 0 || jump_mask_margin_px > 32)
    throw Error("depth edges: parameter jump_mask_margin_px must be in [0, 32], got " + std::to_string(jump_mask_margin_px));
  requireOddSize(crease_erosion_px, "crease_erosion_px");
  requireOddSize(contour_dilation_px, "contour_dilation_px");
}

void computeDepthEdges(const cv::Mat& depth_m, const DepthEdgeParams& p, DepthEdgeImages& out) {
  p.validate();
  if (depth_m.type() != CV_32FC1) throw Error("depth edges: depth image must be CV_32FC1 metres");
  for (cv::Mat* m : {&out.valid, &out.d1_h, &out.d1_v, &out.d2_h, &out.d2_v, &out.jump_edges, &out.crease_edges,
                     &out.contours, &out.dilated_contours, &out.jump_h, &out.jump_v, &out.d2_mask_h, &out.d2_mask_v})
    own(*m);
  const cv::Size size = depth_m.size();
  const bool scaled = p.mode == DepthEdgeParams::Mode::DepthScaled;

  // Derivatives in mm per pixel.
  diffRows(depth_m, p.k1_px, 1000.0f / float(2 * p.k1_px), out.d1_h);
  diffCols(depth_m, p.k1_px, 1000.0f / float(2 * p.k1_px), out.d1_v);
  out.valid.create(size, CV_8UC1);
  out.jump_edges.create(size, CV_8UC1);
  cv::Mat& jump_h = out.jump_h;
  cv::Mat& jump_v = out.jump_v;
  jump_h.create(size, CV_8UC1);
  jump_v.create(size, CV_8UC1);
  const float t1 = float(p.jump_threshold_mm_px), t2 = float(p.crease_threshold_mm_px2),
              t2c = float(p.concave_threshold_mm_px2);
  const int k1 = p.k1_px;
  for (int v = 0; v < size.height; ++v) {
    const float* z = depth_m.ptr<float>(v);
    const float* zu = depth_m.ptr<float>(std::max(v - k1, 0));
    const float* zd = depth_m.ptr<float>(std::min(v + k1, size.height - 1));
    const float* dh = out.d1_h.ptr<float>(v);
    const float* dv = out.d1_v.ptr<float>(v);
    uchar* valid = out.valid.ptr<uchar>(v);
    uchar* jh = jump_h.ptr<uchar>(v);
    uchar* jv = jump_v.ptr<uchar>(v);
    for (int u = 0; u < size.width; ++u) {
      valid[u] = (z[u] > 0.0f && z[u] < std::numeric_limits<float>::infinity()) ? 255 : 0;
      // Threshold scaled by the nearer tap: a jump is judged at the noise of its near side.
      float th = t1, tv = t1;
      if (scaled) {
        const float zh = (u >= k1 && u + k1 < size.width) ? std::min(z[u - k1], z[u + k1]) : 0.0f;
        const float zv = std::min(zu[u], zd[u]);
        th *= zh * zh;
        tv *= zv * zv;
      }
      // NaN derivatives compare false: missing depth is never an edge.
      jh[u] = std::abs(dh[u]) > th ? 255 : 0;
      jv[u] = std::abs(dv[u]) > tv ? 255 : 0;
    }
  }
  cv::bitwise_or(jump_h, jump_v, out.jump_edges);

  if (p.use_creases) {
    diffRows(out.d1_h, p.k2_px, 1.0f / float(2 * p.k2_px), out.d2_h);
    diffCols(out.d1_v, p.k2_px, 1.0f / float(2 * p.k2_px), out.d2_v);
    // The second derivative of row (column) u sees a jump when one of its
    // first-derivative taps u +- k2 lies on a jump edge of the same direction:
    // the mask is that dilation, with a line element along the derivative.
    const int reach = p.k2_px + p.jump_mask_margin_px;
    cv::Mat& mask_h = out.d2_mask_h;
    cv::Mat& mask_v = out.d2_mask_v;
    cv::dilate(jump_h, mask_h, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * reach + 1, 1)));
    cv::dilate(jump_v, mask_v, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(1, 2 * reach + 1)));
    cv::Mat& crease = out.contours;  // raw crease edges; contours are rebuilt below
    crease.create(size, CV_8UC1);
    for (int v = 0; v < size.height; ++v) {
      const float* z = depth_m.ptr<float>(v);
      const float* dh = out.d2_h.ptr<float>(v);
      const float* dv = out.d2_v.ptr<float>(v);
      const uchar* mh = mask_h.ptr<uchar>(v);
      const uchar* mv = mask_v.ptr<uchar>(v);
      uchar* c = crease.ptr<uchar>(v);
      for (int u = 0; u < size.width; ++u) {
        const float s = scaled ? z[u] * z[u] : 1.0f;  // NaN depth -> NaN thresholds -> no edge
        const float convex = t2 * s, concave = -t2c * s;
        c[u] = ((!mh[u] && (dh[u] > convex || dh[u] < concave)) || (!mv[u] && (dv[u] > convex || dv[u] < concave)))
                   ? 255 : 0;
      }
    }
    if (p.crease_erosion_px > 1)
      cv::erode(crease, out.crease_edges, square(p.crease_erosion_px));
    else
      crease.copyTo(out.crease_edges);
    cv::bitwise_or(out.jump_edges, out.crease_edges, out.contours);
  } else {
    out.d2_h.release();
    out.d2_v.release();
    out.crease_edges.create(size, CV_8UC1);
    out.crease_edges.setTo(0);
    out.jump_edges.copyTo(out.contours);
  }
  if (p.contour_dilation_px > 1)
    cv::dilate(out.contours, out.dilated_contours, square(p.contour_dilation_px));
  else
    out.contours.copyTo(out.dilated_contours);
}

}  // namespace vsgrasp
