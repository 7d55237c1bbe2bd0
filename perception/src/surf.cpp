// SURF after Bay et al., CVIU 2008. Section numbers refer to that paper.
#include "vsgrasp/perception/surf.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

namespace surf {

cv::Mat integralImage(const cv::Mat& grey8) {
  CV_Assert(grey8.type() == CV_8UC1);
  cv::Mat sum;
  cv::integral(grey8, sum, CV_32S);
  return sum;
}

int boxSum(const cv::Mat& I, int x, int y, int w, int h) {
  const int cols = I.cols - 1, rows = I.rows - 1;
  const int x0 = std::clamp(x, 0, cols), x1 = std::clamp(x + w, 0, cols);
  const int y0 = std::clamp(y, 0, rows), y1 = std::clamp(y + h, 0, rows);
  const int* r0 = I.ptr<int>(y0);
  const int* r1 = I.ptr<int>(y1);
  return r1[x1] - r1[x0] - r0[x1] + r0[x0];
}

HessianResponse hessian(const cv::Mat& I, int x, int y, int L) {
  // §3.1, Fig. 1: lobes of l = L/3; Dyy: three l-tall lobes (+1 -2 +1) of
  // width 2l - 1; Dxx transposed; Dxy: four l x l lobes (+1 -1 -1 +1) one
  // pixel apart. Corner (x0, y0) is the filter's top-left pixel.
  const int l = L / 3, x0 = x - L / 2, y0 = y - L / 2, b = (l + 1) / 2 - 1;  // band of 2l-1 rows from l - b
  // Each lobe is normalised by its own area (OpenCV's convention, so the
  // Hessian threshold means the same as there): responses are differences of
  // mean intensities, independent of the filter size.
  const float inv_lobe = 1.0f / float(l * (2 * l - 1)), inv_square = 1.0f / float(l * l);
  HessianResponse r;
  const int c = L / 2;  // centre offset; Dxy lobes sit either side of the centre row and column
  r.dxx = float(boxSum(I, x0, y0 + l - b, L, 2 * l - 1) - 3 * boxSum(I, x0 + l, y0 + l - b, l, 2 * l - 1)) * inv_lobe;
  r.dyy = float(boxSum(I, x0 + l - b, y0, 2 * l - 1, L) - 3 * boxSum(I, x0 + l - b, y0 + l, 2 * l - 1, l)) * inv_lobe;
  r.dxy = float(boxSum(I, x0 + c - l, y0 + c - l, l, l) - boxSum(I, x0 + c + 1, y0 + c - l, l, l) -
                boxSum(I, x0 + c - l, y0 + c + 1, l, l) + boxSum(I, x0 + c + 1, y0 + c + 1, l, l)) *
          inv_square;
  return r;
}

std::vector<int> filterSizes(int octave, int n) {
  // §4.1: octave 0 starts at 9 with steps of 6; each octave doubles the step
  // and starts at the second size of the previous one.
  int first = 9;
  for (int o = 1; o <= octave; ++o) first += 6 << (o - 1);
  std::vector<int> sizes;
  for (int i = 0; i < n; ++i) sizes.push_back(first + i * (6 << octave));
  return sizes;
}

}  // namespace surf

namespace {

using surf::boxSum;

// Haar wavelet responses (§4.2) of side 2h at pixel (x, y): right minus left, bottom minus top.
inline void haar(const cv::Mat& I, int x, int y, int h, float& dx, float& dy) {
  if (x - h >= 0 && y - h >= 0 && x + h < I.cols && y + h < I.rows) {  // inside: nine corners, no clipping
    const int* t = I.ptr<int>(y - h);
    const int* m = I.ptr<int>(y);
    const int* b = I.ptr<int>(y + h);
    const int l = x - h, c = x, r = x + h;
    dx = float((b[r] - t[r] - b[c] + t[c]) - (b[c] - t[c] - b[l] + t[l]));
    dy = float((b[r] - m[r] - b[l] + m[l]) - (m[r] - t[r] - m[l] + t[l]));
    return;
  }
  dx = float(boxSum(I, x, y - h, h, 2 * h) - boxSum(I, x - h, y - h, h, 2 * h));
  dy = float(boxSum(I, x - h, y, 2 * h, h) - boxSum(I, x - h, y - h, 2 * h, h));
}

// Gaussian weights in units of s, computed once.
struct Weights {
  float orientation[13][13];  // sigma 2s, (i, j) in [-6, 6]
  float descriptor[20][20];   // sigma 3.3s, sample centres (k - 9.5)
  Weights() {
    for (int i = -6; i <= 6; ++i)
      for (int j = -6; j <= 6; ++j) orientation[i + 6][j + 6] = std::exp(-float(i * i + j * j) / 8.f);
    for (int k = 0; k < 20; ++k)
      for (int m = 0; m < 20; ++m) {
        const float u = float(m) - 9.5f, v = float(k) - 9.5f;
        descriptor[k][m] = std::exp(-(u * u + v * v) / (2.f * 3.3f * 3.3f));
      }
  }
};
const Weights& weights() {
  static const Weights w;
  return w;
}

struct Layer {
  int size;
  cv::Mat det;        // CV_32F on the octave's sample grid
  cv::Mat laplacian;  // CV_8S sign of the trace
};

// Determinant and Laplacian sign of one filter size on a grid of samples.
// Grid point (gx, gy) is pixel (margin + gx * step, margin + gy * step).
void computeLayer(const cv::Mat& I, int L, int step, int margin, int nx, int ny, Layer& out) {
  out.size = L;
  out.det.create(ny, nx, CV_32F);
  out.laplacian.create(ny, nx, CV_8S);
  const int l = L / 3, half = L / 2, b = (l + 1) / 2 - 1;
  const float inv_lobe = 1.0f / float(l * (2 * l - 1)), inv_square = 1.0f / float(l * l);  // as hessian()
  const int stride = int(I.step1());
  // Offsets of the box corners relative to the integral pixel of the filter's
  // top-left corner: all filters are then two adds per corner.
  struct Box {
    int a, b, c, d;
    int w;
  };
  auto box = [&](int bx, int by, int bw, int bh, int weight) {
    return Box{by * stride + bx, by * stride + bx + bw, (by + bh) * stride + bx, (by + bh) * stride + bx + bw, weight};
  };
  const Box xx[2] = {box(0, l - b, L, 2 * l - 1, 1), box(l, l - b, l, 2 * l - 1, -3)};
  const Box yy[2] = {box(l - b, 0, 2 * l - 1, L, 1), box(l - b, l, 2 * l - 1, l, -3)};
  const int c = half;
  const Box xy[4] = {box(c - l, c - l, l, l, 1), box(c + 1, c - l, l, l, -1), box(c - l, c + 1, l, l, -1),
                     box(c + 1, c + 1, l, l, 1)};
  const int* base = I.ptr<int>(0);
  for (int gy = 0; gy < ny; ++gy) {
    float* d = out.det.ptr<float>(gy);
    schar* s = out.laplacian.ptr<schar>(gy);
    const int* row = base + (margin + gy * step - half) * stride + margin - half;
    int gx = 0;
    if (step == 1) {
      // Octave 0 holds most of the work: neighbouring samples read
      // neighbouring integral pixels, four at a time.
      const cv::v_float32x4 vl = cv::v_setall_f32(inv_lobe), vs = cv::v_setall_f32(inv_square);
      const cv::v_float32x4 k081 = cv::v_setall_f32(0.81f);
      auto sum = [&](const Box& q, const int* p) {
        return (cv::v_load(p + q.d) - cv::v_load(p + q.b) - cv::v_load(p + q.c) + cv::v_load(p + q.a));
      };
      for (; gx + 4 <= nx; gx += 4) {
        const int* p = row + gx;
        const cv::v_int32x4 sxx = sum(xx[0], p) - cv::v_setall_s32(3) * sum(xx[1], p);
        const cv::v_int32x4 syy = sum(yy[0], p) - cv::v_setall_s32(3) * sum(yy[1], p);
        const cv::v_int32x4 sxy = sum(xy[0], p) - sum(xy[1], p) - sum(xy[2], p) + sum(xy[3], p);
        const cv::v_float32x4 dxx = cv::v_cvt_f32(sxx) * vl, dyy = cv::v_cvt_f32(syy) * vl,
                              dxy = cv::v_cvt_f32(sxy) * vs;
        cv::v_store(d + gx, dxx * dyy - k081 * dxy * dxy);
        const cv::v_float32x4 trace = dxx + dyy;
        float t[4];
        cv::v_store(t, trace);
        for (int k = 0; k < 4; ++k) s[gx + k] = t[k] >= 0 ? 1 : -1;
      }
    }
    for (; gx < nx; ++gx) {
      const int* p = row + gx * step;
      int sxx = 0, syy = 0, sxy = 0;
      for (const Box& q : xx) sxx += q.w * (p[q.d] - p[q.b] - p[q.c] + p[q.a]);
      for (const Box& q : yy) syy += q.w * (p[q.d] - p[q.b] - p[q.c] + p[q.a]);
      for (const Box& q : xy) sxy += q.w * (p[q.d] - p[q.b] - p[q.c] + p[q.a]);
      const float dxx = float(sxx) * inv_lobe, dyy = float(syy) * inv_lobe, dxy = float(sxy) * inv_square;
      d[gx] = dxx * dyy - 0.81f * dxy * dxy;
      s[gx] = (dxx + dyy) >= 0 ? 1 : -1;
    }
  }
}

// Where a point of the image SURF searches lies in the caller's: the same, or
// for the doubled image u = 2x + 0.5 (cv::resize's pixel centres), sizes x 2.
struct Working {
  bool doubled = false;
  float toInput(float u) const { return doubled ? (u - 0.5f) * 0.5f : u; }
  float toWorking(float x) const { return doubled ? 2.f * x + 0.5f : x; }
  float scale() const { return doubled ? 2.f : 1.f; }
};

// §4.1: 3x3x3 maximum, then a 3D quadratic fit for sub-pixel, sub-scale position.
void findExtrema(const std::vector<Layer>& layers, int octave, int step, int margin, float threshold,
                 const cv::Mat& mask, const Working& working, std::vector<cv::KeyPoint>& out) {
  const int ny = layers[0].det.rows, nx = layers[0].det.cols;
  for (std::size_t li = 1; li + 1 < layers.size(); ++li) {
    const cv::Mat &lo = layers[li - 1].det, &mid = layers[li].det, &hi = layers[li + 1].det;
    for (int gy = 1; gy + 1 < ny; ++gy) {
      const float* m = mid.ptr<float>(gy);
      for (int gx = 1; gx + 1 < nx; ++gx) {
        const float v = m[gx];
        if (!(v > threshold)) continue;
        bool is_max = true;
        for (int dy = -1; dy <= 1 && is_max; ++dy) {
          const float* r[3] = {lo.ptr<float>(gy + dy), mid.ptr<float>(gy + dy), hi.ptr<float>(gy + dy)};
          for (int k = 0; k < 3 && is_max; ++k)
            for (int dx = -1; dx <= 1; ++dx)
              if ((k != 1 || dy != 0 || dx != 0) && r[k][gx + dx] >= v) {
                is_max = false;
                break;
              }
        }
        if (!is_max) continue;
        auto at = [&](const cv::Mat& img, int y, int x) { return double(img.at<float>(y, x)); };
        // Gradient and Hessian by central differences on the (x, y, layer) grid.
        const double g[3] = {(at(mid, gy, gx + 1) - at(mid, gy, gx - 1)) / 2,
                             (at(mid, gy + 1, gx) - at(mid, gy - 1, gx)) / 2, (at(hi, gy, gx) - at(lo, gy, gx)) / 2};
        const double dxx = at(mid, gy, gx + 1) + at(mid, gy, gx - 1) - 2 * v;
        const double dyy = at(mid, gy + 1, gx) + at(mid, gy - 1, gx) - 2 * v;
        const double dss = at(hi, gy, gx) + at(lo, gy, gx) - 2 * v;
        const double dxy =
            (at(mid, gy + 1, gx + 1) - at(mid, gy + 1, gx - 1) - at(mid, gy - 1, gx + 1) + at(mid, gy - 1, gx - 1)) / 4;
        const double dxs = (at(hi, gy, gx + 1) - at(hi, gy, gx - 1) - at(lo, gy, gx + 1) + at(lo, gy, gx - 1)) / 4;
        const double dys = (at(hi, gy + 1, gx) - at(hi, gy - 1, gx) - at(lo, gy + 1, gx) + at(lo, gy - 1, gx)) / 4;
        const cv::Matx33d H(dxx, dxy, dxs, dxy, dyy, dys, dxs, dys, dss);
        cv::Vec3d off;
        if (!cv::solve(H, cv::Vec3d(-g[0], -g[1], -g[2]), off, cv::DECOMP_LU)) continue;
        if (std::abs(off[0]) > 1 || std::abs(off[1]) > 1 || std::abs(off[2]) > 1) continue;
        const float x = float(margin + (gx + off[0]) * step), y = float(margin + (gy + off[1]) * step);
        const int size_step = layers[li + 1].size - layers[li].size;
        const float size = float(layers[li].size + off[2] * size_step);
        if (!mask.empty()) {  // the caller's mask, at the caller's resolution
          const int mx = cvRound(working.toInput(x)), my = cvRound(working.toInput(y));
          if (mx < 0 || my < 0 || mx >= mask.cols || my >= mask.rows || !mask.at<uchar>(my, mx)) continue;
        }
        cv::KeyPoint kp(cv::Point2f(x, y), size, -1.f, v, octave, layers[li].laplacian.at<schar>(gy, gx));
        out.push_back(kp);
      }
    }
  }
}

// §4.2: dominant orientation from Haar responses of size 4s within radius 6s,
// Gaussian-weighted (sigma 2s), summed in a sliding window of pi/3.
float orientation(const cv::Mat& I, const cv::KeyPoint& kp) {
  const float s = 1.2f * kp.size / 9.f;
  const int h = std::max(1, cvRound(2 * s));  // half of the 4s wavelet
  struct R {
    float angle, dx, dy;
  };
  R resp[120];
  int n = 0;
  const Weights& W = weights();
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j) {
      if (i * i + j * j >= 36) continue;
      const int x = cvRound(kp.pt.x + i * s), y = cvRound(kp.pt.y + j * s);
      float dx, dy;
      haar(I, x, y, h, dx, dy);
      const float w = W.orientation[i + 6][j + 6];
      resp[n++] = {cv::fastAtan2(dy, dx), w * dx, w * dy};  // degrees, 0.3 degree accuracy
    }
  // Sliding window of pi/3 in steps of 5 degrees: responses are binned by
  // angle, and the window sums 12 consecutive bins (the orientation itself is
  // the angle of the summed vector, not quantised).
  constexpr int kBins = 72, kWindow = 12;
  float bin_x[kBins] = {}, bin_y[kBins] = {};
  for (int i = 0; i < n; ++i) {
    const int b = std::min(kBins - 1, int(resp[i].angle / 5.f));
    bin_x[b] += resp[i].dx;
    bin_y[b] += resp[i].dy;
  }
  double sx = 0, sy = 0;
  for (int b = 0; b < kWindow; ++b) sx += bin_x[b], sy += bin_y[b];
  double best = -1, bx = 0, by = 0;
  for (int start = 0; start < kBins; ++start) {
    const double m = sx * sx + sy * sy;
    if (m > best) best = m, bx = sx, by = sy;
    const int out = start, in = (start + kWindow) % kBins;
    sx += bin_x[in] - bin_x[out];
    sy += bin_y[in] - bin_y[out];
  }
  float deg = float(std::atan2(by, bx) * 180.0 / CV_PI);
  if (deg < 0) deg += 360.f;
  if (deg >= 360.f) deg -= 360.f;
  return deg;
}

// §4.3: 20s window aligned with the orientation, 4x4 sub-regions of 5x5
// samples, Haar size 2s, Gaussian-weighted (sigma 3.3s), sums of dx, dy,
// |dx|, |dy| (extended: split by the sign of the other), unit length.
void describe(const cv::Mat& I, const cv::KeyPoint& kp, bool extended, float* desc) {
  const float s = 1.2f * kp.size / 9.f;
  const int h = std::max(1, cvRound(s));  // half of the 2s wavelet
  const float theta = kp.angle < 0 ? 0.f : float(kp.angle * CV_PI / 180.0);
  const float c = std::cos(theta), sn = std::sin(theta);
  const int dims = extended ? 8 : 4;
  std::fill(desc, desc + 16 * dims, 0.f);
  const Weights& W = weights();
  for (int k = 0; k < 20; ++k)
    for (int m = 0; m < 20; ++m) {
      const float u = (float(m) - 9.5f), v = (float(k) - 9.5f);  // sample position in units of s
      const int x = cvRound(kp.pt.x + (c * u - sn * v) * s), y = cvRound(kp.pt.y + (sn * u + c * v) * s);
      float dx, dy;
      haar(I, x, y, h, dx, dy);
      const float w = W.descriptor[k][m];
      const float rx = w * (c * dx + sn * dy), ry = w * (-sn * dx + c * dy);  // in the keypoint's frame
      float* d = desc + ((k / 5) * 4 + m / 5) * dims;
      if (!extended) {
        d[0] += rx, d[1] += ry, d[2] += std::abs(rx), d[3] += std::abs(ry);
      } else {
        if (ry >= 0)
          d[0] += rx, d[1] += std::abs(rx);
        else
          d[2] += rx, d[3] += std::abs(rx);
        if (rx >= 0)
          d[4] += ry, d[5] += std::abs(ry);
        else
          d[6] += ry, d[7] += std::abs(ry);
      }
    }
  double norm = 0;
  for (int i = 0; i < 16 * dims; ++i) norm += double(desc[i]) * desc[i];
  const float inv = norm > 0 ? float(1.0 / std::sqrt(norm)) : 0.f;
  for (int i = 0; i < 16 * dims; ++i) desc[i] *= inv;
}

cv::Mat toGrey8(cv::InputArray image) {
  const cv::Mat img = image.getMat();
  if (img.empty()) return img;
  if (img.depth() != CV_8U)
    throw Error("SURF: image must be 8-bit grey or colour (got depth " + std::to_string(img.depth()) + ", " +
                std::to_string(img.channels()) + " channel(s))");
  if (img.channels() == 1) return img;
  cv::Mat grey;
  if (img.channels() == 3)
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  else if (img.channels() == 4)
    cv::cvtColor(img, grey, cv::COLOR_BGRA2GRAY);
  else
    throw Error("SURF: image must have 1, 3 or 4 channels, got " + std::to_string(img.channels()));
  return grey;
}

}  // namespace

Surf::Surf(double threshold, int octaves, int layers, bool extended, bool upright, bool upsample)
    : threshold_(threshold),
      octaves_(octaves),
      layers_(layers),
      extended_(extended),
      upright_(upright),
      upsample_(upsample) {
  setHessianThreshold(threshold);
  setNOctaves(octaves);
  setNOctaveLayers(layers);
}

cv::Ptr<Surf> Surf::create(double t, int o, int l, bool e, bool u, bool up) {
  return cv::Ptr<Surf>(new Surf(t, o, l, e, u, up));
}

void Surf::setHessianThreshold(double t) {
  if (!(t >= 0) || !std::isfinite(t)) throw Error("SURF: hessianThreshold must be >= 0, got " + std::to_string(t));
  threshold_ = t;
}
void Surf::setNOctaves(int n) {
  if (n < 1 || n > 8) throw Error("SURF: nOctaves must be in [1, 8], got " + std::to_string(n));
  octaves_ = n;
}
void Surf::setNOctaveLayers(int n) {
  if (n < 1 || n > 8) throw Error("SURF: nOctaveLayers must be in [1, 8], got " + std::to_string(n));
  layers_ = n;
}

void Surf::detectAndCompute(cv::InputArray image, cv::InputArray mask_in, std::vector<cv::KeyPoint>& keypoints,
                            cv::OutputArray descriptors, bool useProvidedKeypoints) {
  const cv::Mat grey = toGrey8(image);
  const cv::Mat mask = mask_in.getMat();
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != grey.size()))
    throw Error("SURF: mask must be CV_8UC1 of the image's size");
  if (!useProvidedKeypoints) keypoints.clear();
  if (grey.empty() || grey.cols < 2 || grey.rows < 2) {
    if (descriptors.needed()) descriptors.release();
    keypoints.clear();
    return;
  }
  const Working working{upsample_};
  cv::Mat searched = grey;
  if (working.doubled) {
    // The integral image is int32: 255 x pixels must stay below 2^31.
    if (double(grey.total()) * 4 > double(INT32_MAX) / 255)
      throw Error("SURF: image of " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                  " px is too large to upsample (integral image overflow)");
    cv::resize(grey, searched, cv::Size(2 * grey.cols, 2 * grey.rows), 0, 0, cv::INTER_LINEAR_EXACT);
  }
  const cv::Mat I = surf::integralImage(searched);

  // Provided keypoints keep their position and size as given (no round trip through the doubled image's).
  const std::vector<cv::KeyPoint> provided =
      working.doubled && useProvidedKeypoints ? keypoints : std::vector<cv::KeyPoint>();
  if (useProvidedKeypoints) {
    for (cv::KeyPoint& kp : keypoints)
      kp.pt = {working.toWorking(kp.pt.x), working.toWorking(kp.pt.y)}, kp.size *= working.scale();
  } else {
    std::vector<Layer> layers(layers_ + 2);
    const int first_octave = working.doubled ? -1 : 0;
    for (int o = 0; o < octaves_ - first_octave; ++o) {
      const std::vector<int> sizes = surf::filterSizes(o, layers_ + 2);
      const int step = 1 << o;
      const int margin = sizes.back() / 2 + 1;  // the largest filter of the octave fits
      const int nx = (searched.cols - 2 * margin) / step + 1, ny = (searched.rows - 2 * margin) / step + 1;
      if (searched.cols <= 2 * margin || searched.rows <= 2 * margin || nx < 3 || ny < 3) break;
      for (std::size_t i = 0; i < sizes.size(); ++i) computeLayer(I, sizes[i], step, margin, nx, ny, layers[i]);
      findExtrema(layers, o + first_octave, step, margin, float(threshold_), mask, working, keypoints);
    }
  }
  for (cv::KeyPoint& kp : keypoints) kp.angle = upright_ ? 0.f : orientation(I, kp);
  if (descriptors.needed()) {
    descriptors.create(int(keypoints.size()), descriptorSize(), CV_32F);
    cv::Mat d = descriptors.getMat();
    for (std::size_t i = 0; i < keypoints.size(); ++i) describe(I, keypoints[i], extended_, d.ptr<float>(int(i)));
  }
  if (!working.doubled) return;
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    cv::KeyPoint& kp = keypoints[i];
    if (useProvidedKeypoints)
      kp.pt = provided[i].pt, kp.size = provided[i].size;
    else
      kp.pt = {working.toInput(kp.pt.x), working.toInput(kp.pt.y)}, kp.size /= working.scale();
  }
}

}  // namespace vsgrasp
