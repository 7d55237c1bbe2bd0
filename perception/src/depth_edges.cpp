#include "vsgrasp/perception/depth_edges.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "depth_edge_stages.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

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

// Row v of out = (in(v, u + k) - in(v, u - k)) * scale; NaN where a tap is outside.
void diffRow(const cv::Mat& in, int v, int k, float scale, cv::Mat& out) {
  const float* a = in.ptr<float>(v);
  float* o = out.ptr<float>(v);
  const int lo = std::min(k, in.cols), hi = std::max(lo, in.cols - k);
  for (int u = 0; u < lo; ++u) o[u] = kNaN;
  for (int u = lo; u < hi; ++u) o[u] = (a[u + k] - a[u - k]) * scale;
  for (int u = hi; u < in.cols; ++u) o[u] = kNaN;
}

// Row v of out = (in(v + k, u) - in(v - k, u)) * scale; NaN where a tap is outside.
void diffColRow(const cv::Mat& in, int v, int k, float scale, cv::Mat& out) {
  float* o = out.ptr<float>(v);
  if (v < k || v + k >= in.rows) {
    for (int u = 0; u < in.cols; ++u) o[u] = kNaN;
    return;
  }
  const float* up = in.ptr<float>(v - k);
  const float* dn = in.ptr<float>(v + k);
  for (int u = 0; u < in.cols; ++u) o[u] = (dn[u] - up[u]) * scale;
}

// On binary (0/255) images, as cv::dilate / cv::erode with a line element of
// 2 r + 1 px and the default border (pixels outside the image count for
// nothing): the same output, several times faster on these sparse masks.
enum class Morph { Dilate, Erode };

// Along rows: a window OR (AND) by doubling spans, 1, 2, 4, ... px, on a
// padded copy of each row (so `in` may be `out`).
void lineMorphologyRows(const cv::Mat& in, int r, Morph op, cv::Mat& out) {
  const int w = in.cols, n = w + 2 * r, window = 2 * r + 1;
  const uchar identity = op == Morph::Dilate ? 0 : 255;
  thread_local std::vector<uchar> a, b;
  a.resize(n);
  b.resize(n);
  out.create(in.size(), CV_8UC1);
  for (int v = 0; v < in.rows; ++v) {
    std::fill(a.begin(), a.begin() + r, identity);
    std::copy(in.ptr<uchar>(v), in.ptr<uchar>(v) + w, a.begin() + r);
    std::fill(a.begin() + r + w, a.end(), identity);
    uchar *src = a.data(), *dst = b.data();
    int span = 1;  // src[i] combines padded pixels i .. i + span - 1
    for (; 2 * span <= window; span *= 2, std::swap(src, dst)) {
      if (op == Morph::Dilate)
        for (int i = 0; i + 2 * span <= n; ++i) dst[i] = src[i] | src[i + span];
      else
        for (int i = 0; i + 2 * span <= n; ++i) dst[i] = src[i] & src[i + span];
    }
    uchar* o = out.ptr<uchar>(v);
    const int tail = window - span;  // the last span of the window starts here
    if (op == Morph::Dilate)
      for (int u = 0; u < w; ++u) o[u] = src[u] | src[u + tail];
    else
      for (int u = 0; u < w; ++u) o[u] = src[u] & src[u + tail];
  }
}

// Along columns: a running count of set pixels in each column's window;
// set = any (Dilate) or all of the window's rows inside the image (Erode).
// `in` and `out` must differ.
void lineMorphologyCols(const cv::Mat& in, int r, Morph op, cv::Mat& out) {
  if (r > 127) throw Error("depth edges: line element longer than 255 px");
  const int w = in.cols, h = in.rows;
  out.create(in.size(), CV_8UC1);
  thread_local std::vector<uchar> count;
  count.assign(w, 0);
  uchar* c = count.data();
  auto add = [&](int v) {
    const uchar* s = in.ptr<uchar>(v);
    for (int u = 0; u < w; ++u) c[u] += s[u] != 0;
  };
  auto remove = [&](int v) {
    const uchar* s = in.ptr<uchar>(v);
    for (int u = 0; u < w; ++u) c[u] -= s[u] != 0;
  };
  for (int v = 0; v < std::min(r, h); ++v) add(v);
  for (int v = 0; v < h; ++v) {
    if (v + r < h) add(v + r);
    if (v - r - 1 >= 0) remove(v - r - 1);
    uchar* o = out.ptr<uchar>(v);
    if (op == Morph::Dilate) {
      for (int u = 0; u < w; ++u) o[u] = c[u] ? 255 : 0;
    } else {
      const uchar rows = uchar(std::min(h - 1, v + r) - std::max(0, v - r) + 1);
      for (int u = 0; u < w; ++u) o[u] = c[u] == rows ? 255 : 0;
    }
  }
}

}  // namespace

const char* toString(DepthEdgeParams::Mode mode) {
  switch (mode) {
    case DepthEdgeParams::Mode::Fixed:
      return "fixed";
    case DepthEdgeParams::Mode::DepthScaled:
      return "depth_scaled";
    case DepthEdgeParams::Mode::NoiseScaled:
      return "noise_scaled";
  }
  return "?";
}

void NoiseScaling::validate() const {
  auto positive = [](double v, const char* name, double hi) {
    if (!(v > 0.0 && v <= hi))
      throw Error(std::string("depth edges: parameter noise.") + name + " must be in (0, " + std::to_string(hi) +
                  "], got " + std::to_string(v));
  };
  positive(jump_multiple, "jump_multiple", 1000.0);
  positive(convex_multiple, "convex_multiple", 1000.0);
  positive(concave_multiple, "concave_multiple", 1000.0);
  positive(min_cylinder_radius_m, "min_cylinder_radius_m", 1.0);
  positive(profile_sigma_z_mm, "profile_sigma_z_mm", 1000.0);
  if (!(max_surface_slant_rad > 0.1 && max_surface_slant_rad < 1.5))
    throw Error("depth edges: parameter noise.max_surface_slant must be in (0.1, 1.5) rad, got " +
                std::to_string(max_surface_slant_rad));
  estimation.validate();
}

DepthEdgeParams resolveThresholds(const DepthEdgeParams& p, double sigma, double f) {
  if (p.mode != DepthEdgeParams::Mode::NoiseScaled) return p;
  p.noise.validate();
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) throw Error("depth edges: noise level must be finite and >= 0");
  if (!(f > 1.0) || !std::isfinite(f))
    throw Error("depth edges: focal length must be > 1 px, got " + std::to_string(f));
  const NoiseScaling& n = p.noise;
  DepthEdgeParams r = p;
  r.mode = DepthEdgeParams::Mode::DepthScaled;
  const double px_mm = 1000.0 / f;                                    // a pixel's footprint at 1 m, mm
  const double slant_d1 = px_mm * std::tan(n.max_surface_slant_rad);  // mm/px at 1 m
  const double sigma_z = sigma / secondDerivativeNoiseGain(p.k1_px, p.k2_px);
  const double sigma_d1 = sigma_z * std::sqrt(2.0) / (2.0 * p.k1_px);
  r.jump_threshold_mm_px = std::max(slant_d1, n.jump_multiple * sigma_d1);
  r.convex_threshold_mm_px2 = std::max(px_mm * px_mm / (1000.0 * n.min_cylinder_radius_m), n.convex_multiple * sigma);
  r.concave_threshold_mm_px2 = std::max(2.0 * slant_d1 * slant_d1 / 1000.0, n.concave_multiple * sigma);
  return r;
}

void DepthEdgeParams::validate() const {
  if (k1_px < 1 || k1_px > 50)
    throw Error("depth edges: parameter k1_px must be in [1, 50], got " + std::to_string(k1_px));
  if (k2_px < 1 || k2_px > 50)
    throw Error("depth edges: parameter k2_px must be in [1, 50], got " + std::to_string(k2_px));
  if (!(jump_threshold_mm_px > 0.0) || !std::isfinite(jump_threshold_mm_px))
    throw Error("depth edges: parameter jump_threshold_mm_px must be positive, got " +
                std::to_string(jump_threshold_mm_px));
  if (!(convex_threshold_mm_px2 > 0.0) || !std::isfinite(convex_threshold_mm_px2))
    throw Error("depth edges: parameter convex_threshold_mm_px2 must be positive, got " +
                std::to_string(convex_threshold_mm_px2));
  if (!(concave_threshold_mm_px2 > 0.0) || !std::isfinite(concave_threshold_mm_px2))
    throw Error("depth edges: parameter concave_threshold_mm_px2 must be positive, got " +
                std::to_string(concave_threshold_mm_px2));
  if (jump_mask_margin_px < 0 || jump_mask_margin_px > 32)
    throw Error("depth edges: parameter jump_mask_margin_px must be in [0, 32], got " +
                std::to_string(jump_mask_margin_px));
  requireOddSize(crease_erosion_px, "crease_erosion_px");
  requireOddSize(contour_dilation_px, "contour_dilation_px");
  if (mode == Mode::NoiseScaled) noise.validate();
}

namespace depth_edge_stages {

namespace {

// One image row of the first stage: the row, the rows k1 above and below it
// (the row itself where they leave the image) and the outputs.
struct JumpRow {
  const float *z, *zu, *zd;
  float *dh, *dv;
  uchar *valid, *jh, *jv, *je;
  float rows_nan;  // NaN on border rows: it taints every vertical derivative there
};

// The nearer tap scales the threshold: a jump is judged at the noise of its
// near side. NaN derivatives compare false: missing depth is never an edge.
inline void jumpPixel(const JumpRow& r, int u, int w, int k1, float s1, JumpThreshold t) {
  const bool inner = u >= k1 && u + k1 < w;
  const float zl = r.z[inner ? u - k1 : u], zr = r.z[inner ? u + k1 : u], zt = r.zu[u], zb = r.zd[u];
  const float a = inner ? (zr - zl) * s1 : kNaN, b = (zb - zt) * s1 + r.rows_nan;
  const float nh = std::min(zl, zr), nv = std::min(zt, zb);
  r.dh[u] = a;
  r.dv[u] = b;
  r.jh[u] = std::abs(a) > t.scale * nh * nh + t.offset ? 255 : 0;
  r.jv[u] = std::abs(b) > t.scale * nv * nv + t.offset ? 255 : 0;
  r.je[u] = r.jh[u] | r.jv[u];
}

// jumpPixel on 16 pixels u..u+15 whose horizontal taps are all inside.
inline void jumpBlock16(const JumpRow& r, int u, int k1, float s1, JumpThreshold t) {
  cv::v_uint32x4 mh[4], mv[4];
  for (int q = 0; q < 4; ++q) {
    const int x = u + 4 * q;
    const cv::v_float32x4 zl = cv::v_load(r.z + x - k1), zr = cv::v_load(r.z + x + k1);
    const cv::v_float32x4 zt = cv::v_load(r.zu + x), zb = cv::v_load(r.zd + x);
    const cv::v_float32x4 a = (zr - zl) * cv::v_setall_f32(s1);
    const cv::v_float32x4 b = (zb - zt) * cv::v_setall_f32(s1) + cv::v_setall_f32(r.rows_nan);
    cv::v_store(r.dh + x, a);
    cv::v_store(r.dv + x, b);
    const cv::v_float32x4 nh = cv::v_min(zl, zr), nv = cv::v_min(zt, zb);
    const cv::v_float32x4 vts = cv::v_setall_f32(t.scale), vtf = cv::v_setall_f32(t.offset);
    mh[q] = cv::v_reinterpret_as_u32(cv::v_abs(a) > cv::v_muladd(nh * nh, vts, vtf));
    mv[q] = cv::v_reinterpret_as_u32(cv::v_abs(b) > cv::v_muladd(nv * nv, vts, vtf));
  }
  const cv::v_uint8x16 h = cv::v_pack_b(mh[0], mh[1], mh[2], mh[3]);
  const cv::v_uint8x16 vv = cv::v_pack_b(mv[0], mv[1], mv[2], mv[3]);
  cv::v_store(r.jh + u, h);
  cv::v_store(r.jv + u, vv);
  cv::v_store(r.je + u, h | vv);
}

// valid = 255 where 0 < z < inf (NaN fails both), on 16 pixels.
inline void validBlock16(const float* z, uchar* valid) {
  cv::v_uint32x4 m[4];
  for (int q = 0; q < 4; ++q) {
    const cv::v_float32x4 zz = cv::v_load(z + 4 * q);
    m[q] = cv::v_reinterpret_as_u32((zz > cv::v_setall_f32(0.0f)) & (zz < cv::v_setall_f32(kInf)));
  }
  cv::v_store(valid, cv::v_pack_b(m[0], m[1], m[2], m[3]));
}

// One image row of the crease stage: depth, D2 and the masks turned into edges.
struct CreaseRow {
  const float *z, *dh, *dv;
  uchar *ch, *cv_;
};

// Thresholds convex = t2 * s, concave = -t2c * s with s = z^2 (or 1); NaN
// depth gives NaN thresholds and no edge. Each mask pixel is read, then
// replaced by the edge.
inline void creasePixel(const CreaseRow& r, int u, CreaseThresholds t) {
  const float s = t.depth_scaled ? r.z[u] * r.z[u] : 1.0f;
  const float convex = t.convex * s, concave = -t.concave * s;
  r.ch[u] = (!r.ch[u] && (r.dh[u] > convex || r.dh[u] < concave)) ? 255 : 0;
  r.cv_[u] = (!r.cv_[u] && (r.dv[u] > convex || r.dv[u] < concave)) ? 255 : 0;
}

inline void creaseBlock16(const CreaseRow& r, int u, CreaseThresholds t) {
  cv::v_uint32x4 eh[4], ev[4];
  for (int q = 0; q < 4; ++q) {
    const int x = u + 4 * q;
    const cv::v_float32x4 zz = cv::v_load(r.z + x);
    const cv::v_float32x4 sc = t.depth_scaled ? zz * zz : cv::v_setall_f32(1.0f);
    const cv::v_float32x4 convex = sc * cv::v_setall_f32(t.convex), concave = sc * cv::v_setall_f32(-t.concave);
    const cv::v_float32x4 a = cv::v_load(r.dh + x), b = cv::v_load(r.dv + x);
    eh[q] = cv::v_reinterpret_as_u32((a > convex) | (a < concave));
    ev[q] = cv::v_reinterpret_as_u32((b > convex) | (b < concave));
  }
  const cv::v_uint8x16 mh = cv::v_load(r.ch + u), mv = cv::v_load(r.cv_ + u);
  cv::v_store(r.ch + u, cv::v_pack_b(eh[0], eh[1], eh[2], eh[3]) & ~mh);
  cv::v_store(r.cv_ + u, cv::v_pack_b(ev[0], ev[1], ev[2], ev[3]) & ~mv);
}

// Row v of maskedCreases.
void creaseRow(const cv::Mat& depth_m, const cv::Mat& d2_h, const cv::Mat& d2_v, int v, CreaseThresholds t,
               cv::Mat& crease_h, cv::Mat& crease_v) {
  const CreaseRow r{depth_m.ptr<float>(v), d2_h.ptr<float>(v), d2_v.ptr<float>(v), crease_h.ptr<uchar>(v),
                    crease_v.ptr<uchar>(v)};
  int u = 0;
  for (; u + 16 <= depth_m.cols; u += 16) creaseBlock16(r, u, t);
  for (; u < depth_m.cols; ++u) creasePixel(r, u, t);
}

}  // namespace

void firstDerivativesAndJumps(const cv::Mat& depth_m, int k1, JumpThreshold jump, DepthEdgeImages& out) {
  const cv::Size size = depth_m.size();
  for (cv::Mat* m : {&out.d1_h, &out.d1_v}) m->create(size, CV_32FC1);
  for (cv::Mat* m : {&out.valid, &out.jump_edges, &out.jump_h, &out.jump_v}) m->create(size, CV_8UC1);
  const int w = size.width;
  const float s1 = 1000.0f / float(2 * k1);
  for (int v = 0; v < size.height; ++v) {
    const bool rows_ok = v >= k1 && v + k1 < size.height;
    const JumpRow r{depth_m.ptr<float>(v),
                    depth_m.ptr<float>(rows_ok ? v - k1 : v),
                    depth_m.ptr<float>(rows_ok ? v + k1 : v),
                    out.d1_h.ptr<float>(v),
                    out.d1_v.ptr<float>(v),
                    out.valid.ptr<uchar>(v),
                    out.jump_h.ptr<uchar>(v),
                    out.jump_v.ptr<uchar>(v),
                    out.jump_edges.ptr<uchar>(v),
                    rows_ok ? 0.0f : kNaN};
    int u = 0;
    for (; u + 16 <= w; u += 16) validBlock16(r.z + u, r.valid + u);
    for (; u < w; ++u) r.valid[u] = (r.z[u] > 0.0f && r.z[u] < kInf) ? 255 : 0;
    u = 0;
    for (; u < std::min(k1, w); ++u) jumpPixel(r, u, w, k1, s1, jump);
    for (const int hi = w - k1; u + 16 <= hi; u += 16) jumpBlock16(r, u, k1, s1, jump);
    for (; u < w; ++u) jumpPixel(r, u, w, k1, s1, jump);
  }
}

void secondDerivatives(const cv::Mat& d1_h, const cv::Mat& d1_v, int k2, cv::Mat& d2_h, cv::Mat& d2_v) {
  d2_h.create(d1_h.size(), CV_32FC1);
  d2_v.create(d1_v.size(), CV_32FC1);
  for (int v = 0; v < d1_h.rows; ++v) diffRow(d1_h, v, k2, 1.0f / float(2 * k2), d2_h);
  for (int v = 0; v < d1_v.rows; ++v) diffColRow(d1_v, v, k2, 1.0f / float(2 * k2), d2_v);
}

void jumpMasks(const cv::Mat& jump_h, const cv::Mat& jump_v, int reach, cv::Mat& mask_h, cv::Mat& mask_v) {
  lineMorphologyRows(jump_h, reach, Morph::Dilate, mask_h);
  lineMorphologyCols(jump_v, reach, Morph::Dilate, mask_v);
}

void maskedCreases(const cv::Mat& depth_m, const cv::Mat& d2_h, const cv::Mat& d2_v, CreaseThresholds t,
                   cv::Mat& crease_h, cv::Mat& crease_v) {
  for (int v = 0; v < depth_m.rows; ++v) creaseRow(depth_m, d2_h, d2_v, v, t, crease_h, crease_v);
}

void secondDerivativesAndCreases(const cv::Mat& depth_m, const cv::Mat& d1_h, const cv::Mat& d1_v, int k2,
                                 CreaseThresholds t, cv::Mat& d2_h, cv::Mat& d2_v, cv::Mat& crease_h,
                                 cv::Mat& crease_v) {
  d2_h.create(d1_h.size(), CV_32FC1);
  d2_v.create(d1_v.size(), CV_32FC1);
  for (int v = 0; v < depth_m.rows; ++v) {  // each row's D2 thresholded while it is in the cache
    diffRow(d1_h, v, k2, 1.0f / float(2 * k2), d2_h);
    diffColRow(d1_v, v, k2, 1.0f / float(2 * k2), d2_v);
    creaseRow(depth_m, d2_h, d2_v, v, t, crease_h, crease_v);
  }
}

void erodeCreases(int size, cv::Mat& crease_h, cv::Mat& crease_v) {
  if (size <= 1) return;
  lineMorphologyRows(crease_h, size / 2, Morph::Erode, crease_h);
  thread_local cv::Mat eroded;  // the column pass cannot work in place
  lineMorphologyCols(crease_v, size / 2, Morph::Erode, eroded);
  eroded.copyTo(crease_v);
}

void contoursAndDilation(const cv::Mat& jump_edges, const cv::Mat& crease_edges, int size, cv::Mat& contours,
                         cv::Mat& dilated_contours) {
  cv::bitwise_or(jump_edges, crease_edges, contours);
  if (size > 1)
    cv::dilate(contours, dilated_contours, square(size));
  else
    contours.copyTo(dilated_contours);
}

}  // namespace depth_edge_stages

void computeDepthEdges(const cv::Mat& depth_m, const DepthEdgeParams& p, DepthEdgeImages& out) {
  using namespace depth_edge_stages;
  p.validate();
  if (p.mode == DepthEdgeParams::Mode::NoiseScaled)
    throw Error("depth edges: noise_scaled thresholds must be resolved for the frame first (resolveThresholds)");
  if (depth_m.type() != CV_32FC1) throw Error("depth edges: depth image must be CV_32FC1 metres");
  for (cv::Mat* m : {&out.valid, &out.d1_h, &out.d1_v, &out.d2_h, &out.d2_v, &out.jump_edges, &out.crease_edges,
                     &out.contours, &out.dilated_contours, &out.jump_h, &out.jump_v, &out.crease_h, &out.crease_v})
    own(*m);
  const bool scaled = p.mode == DepthEdgeParams::Mode::DepthScaled;
  const float t1 = float(p.jump_threshold_mm_px);
  firstDerivativesAndJumps(depth_m, p.k1_px, {scaled ? t1 : 0.0f, scaled ? 0.0f : t1}, out);
  if (p.use_creases) {
    jumpMasks(out.jump_h, out.jump_v, p.k2_px + p.jump_mask_margin_px, out.crease_h, out.crease_v);
    const CreaseThresholds t{float(p.convex_threshold_mm_px2), float(p.concave_threshold_mm_px2), scaled};
    secondDerivativesAndCreases(depth_m, out.d1_h, out.d1_v, p.k2_px, t, out.d2_h, out.d2_v, out.crease_h,
                                out.crease_v);
    erodeCreases(p.crease_erosion_px, out.crease_h, out.crease_v);
    cv::bitwise_or(out.crease_h, out.crease_v, out.crease_edges);
  } else {
    out.d2_h.release();
    out.d2_v.release();
    out.crease_edges.create(depth_m.size(), CV_8UC1);
    out.crease_edges.setTo(0);
  }
  contoursAndDilation(out.jump_edges, out.crease_edges, p.contour_dilation_px, out.contours, out.dilated_contours);
}

}  // namespace vsgrasp

namespace vsgrasp {

EdgeThresholdReport thresholdsForFrame(const cv::Mat& depth_m, double focal_px, const DepthEdgeParams& p) {
  EdgeThresholdReport r;
  r.resolved = p;
  if (p.mode != DepthEdgeParams::Mode::NoiseScaled) return r;
  if (!(focal_px > 1.0)) throw Error("depth edges: focal length must be > 1 px, got " + std::to_string(focal_px));
  const NoiseScaling& n = p.noise;
  // Samples straddling anything steeper than the slant floor are not on a smooth surface.
  const double floor = 1000.0 / focal_px * std::tan(n.max_surface_slant_rad);
  r.noise = estimateDepthNoise(depth_m, p.k1_px, p.k2_px, floor, n.estimation);
  r.from_profile = !r.noise.valid;
  r.sigma_d2_mm_px2 =
      r.noise.valid ? r.noise.sigma_d2_mm_px2 : n.profile_sigma_z_mm * secondDerivativeNoiseGain(p.k1_px, p.k2_px);
  r.focal_px = focal_px;
  r.resolved = resolveThresholds(p, r.sigma_d2_mm_px2, focal_px);
  return r;
}

std::string describe(const EdgeThresholdReport& r, DepthEdgeParams::Mode mode) {
  char buf[512];
  const DepthEdgeParams& t = r.resolved;
  const char* at = mode == DepthEdgeParams::Mode::Fixed ? "" : " at 1 m";
  std::string s;
  if (mode == DepthEdgeParams::Mode::NoiseScaled) {
    if (r.from_profile)
      std::snprintf(buf, sizeof buf, "depth noise: not measurable (%s); camera profile %s's %.2f mm at 1 m used; ",
                    r.noise.reason.c_str(), t.noise.profile.c_str(), t.noise.profile_sigma_z_mm);
    else
      std::snprintf(buf, sizeof buf,
                    "depth noise: sigma_d2 %.4f mm/px^2 at 1 m (white-equivalent sigma_z %.2f mm at 1 m, %d samples, "
                    "f %.0f px); ",
                    r.noise.sigma_d2_mm_px2, r.noise.sigma_z_mm, r.noise.samples, r.focal_px);
    s = buf;
  }
  std::snprintf(buf, sizeof buf, "thresholds%s: jump %.2f mm/px, convex %.3f mm/px^2, concave %.3f mm/px^2 (%s)", at,
                t.jump_threshold_mm_px, t.convex_threshold_mm_px2, t.concave_threshold_mm_px2, toString(mode));
  return s + buf;
}

}  // namespace vsgrasp
