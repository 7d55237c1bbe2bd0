#include "vsgrasp/perception/depth_noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void DepthNoiseParams::validate() const {
  if (stride_px < 1 || stride_px > 64)
    throw Error("depth noise: parameter stride_px must be in [1, 64], got " + std::to_string(stride_px));
  if (min_samples < 10 || min_samples > 10000000)
    throw Error("depth noise: parameter min_samples must be in [10, 10000000], got " + std::to_string(min_samples));
}

double secondDerivativeNoiseGain(int k1, int k2) {
  // D2 = [z(u+k2+k1) - z(u+k2-k1) - z(u-k2+k1) + z(u-k2-k1)] / (4 k1 k2):
  // four distinct taps, or z(u+2k) - 2 z(u) + z(u-2k) when k1 == k2.
  const double sum_sq = k1 == k2 ? 6.0 : 4.0;
  return std::sqrt(sum_sq) / (4.0 * k1 * k2);
}

namespace {

constexpr double kBinM = 0.25;
constexpr int kBins = 24;  // up to 6 m
constexpr int kMinBinSamples = 100;

// A float's bits as an unsigned key of the same order (no NaN here), and back.
std::uint32_t sortKey(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, 4);
  return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}

float fromSortKey(std::uint32_t k) {
  const std::uint32_t b = (k & 0x80000000u) ? (k & 0x7fffffffu) : ~k;
  float x;
  std::memcpy(&x, &b, 4);
  return x;
}

// The value std::nth_element would put at rank k, by three histogram passes
// over 11, 11 and 10 bits of the keys: exact, and linear however many values
// repeat (quantised depth gives many equal D2, which made std::nth_element
// five times slower than on distinct values).
float kthSmallest(const std::vector<float>& v, std::size_t k) {
  thread_local std::vector<std::uint32_t> keys;
  keys.resize(v.size());
  for (std::size_t j = 0; j < v.size(); ++j) keys[j] = sortKey(v[j]);
  std::size_t n = keys.size();
  for (const int shift : {21, 10, 0}) {
    const std::uint32_t mask = shift == 0 ? 0x3ffu : 0x7ffu;
    std::array<std::uint32_t, 2048> hist{};
    for (std::size_t j = 0; j < n; ++j) ++hist[(keys[j] >> shift) & mask];
    std::uint32_t bin = 0;
    for (; k >= hist[bin]; ++bin) k -= hist[bin];
    std::size_t kept = 0;
    for (std::size_t j = 0; j < n; ++j)
      if (((keys[j] >> shift) & mask) == bin) keys[kept++] = keys[j];
    n = kept;
  }
  return fromSortKey(keys[0]);  // every key left is the same
}

// 1.4826 x median absolute deviation around the median (the std of a
// Gaussian). Reorders v.
double robustSigma(std::vector<float>& v) {
  const std::size_t mid = v.size() / 2;
  const float median = kthSmallest(v, mid);
  for (float& x : v) x = std::abs(x - median);
  return 1.4826 * kthSmallest(v, mid);
}

}  // namespace

DepthNoiseEstimate estimateDepthNoise(const cv::Mat& depth_m, int k1, int k2, double jump_floor,
                                      const DepthNoiseParams& p) {
  p.validate();
  if (depth_m.type() != CV_32FC1) throw Error("depth noise: depth image must be CV_32FC1 metres");
  if (k1 < 1 || k2 < 1) throw Error("depth noise: derivative spans must be >= 1 px");
  const int w = depth_m.cols, h = depth_m.rows, r = k1 + k2;
  const float s1 = float(1000.0 / (2 * k1)), s2 = float(1.0 / (2 * k2)), floor = float(jump_floor);
  thread_local std::vector<float> pooled;
  thread_local std::array<std::vector<float>, kBins> binned;
  pooled.clear();
  for (auto& b : binned) b.clear();
  // The taps a, b, c, d at centre - r, - (k2 - k1), + (k2 - k1), + r along one
  // direction; D1 at -k2 is (b - a) s1, at +k2 (d - c) s1.
  auto sample = [&](float z, float a, float b, float c, float d) {
    const float lo = (b - a) * s1, hi = (d - c) * s1;
    const float zz = z * z;
    if (!(std::abs(lo) <= floor * zz && std::abs(hi) <= floor * zz)) return;  // NaN taps fail too
    const float d2 = (hi - lo) * s2;
    pooled.push_back(d2 / zz);
    const int bin = int(z / kBinM);
    if (bin >= 0 && bin < kBins) binned[bin].push_back(d2);
  };
  const int step = p.stride_px, gap = k2 - k1;
  for (int v = r; v + r < h; v += step) {
    const float* row = depth_m.ptr<float>(v);
    for (int u = r; u + r < w; u += step) {
      const float z = row[u];
      if (!(z > 0.0f && z < 1e6f)) continue;
      sample(z, row[u - r], row[u - gap], row[u + gap], row[u + r]);
      sample(z, depth_m.ptr<float>(v - r)[u], depth_m.ptr<float>(v - gap)[u], depth_m.ptr<float>(v + gap)[u],
             depth_m.ptr<float>(v + r)[u]);
    }
  }
  DepthNoiseEstimate e;
  e.samples = int(pooled.size());
  for (int b = 0; b < kBins; ++b)
    if (int(binned[b].size()) >= kMinBinSamples)
      e.bins.push_back({(b + 0.5) * kBinM, int(binned[b].size()), robustSigma(binned[b])});
  if (e.samples < p.min_samples) {
    e.reason = "only " + std::to_string(e.samples) + " smooth-surface samples (< " + std::to_string(p.min_samples) +
               "): no supporting plane in view";
    return e;
  }
  e.sigma_d2_mm_px2 = robustSigma(pooled);
  e.sigma_z_mm = e.sigma_d2_mm_px2 / secondDerivativeNoiseGain(k1, k2);
  if (!(e.sigma_d2_mm_px2 > 0.0)) {
    e.reason = "the smooth surfaces show no depth noise (an exact or noise-free frame)";
    return e;
  }
  e.valid = true;
  return e;
}

}  // namespace vsgrasp
