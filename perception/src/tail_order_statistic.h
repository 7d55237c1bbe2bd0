#pragma once
// Exact order statistics near either end of a sample (the 2nd or 98th
// percentile of a region's heights or extents): a few times faster than
// std::nth_element over the whole sample, the same value.
#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

namespace vsgrasp {

// The value at rank k (0-based, ascending) of v: what std::nth_element(v.begin(),
// v.begin() + k, v.end()) puts at k. For k within an eighth of either end,
// a strided sample of v gives a threshold beyond which some k + 1 values lie
// (from the nearer end); only they are gathered into `scratch` and ordered.
// The k-th value is among them, and there at the same rank. When too few are
// gathered, or v holds NaN (whose order nth_element leaves undefined), v
// itself is partially sorted as before.
inline float tailOrderStatistic(std::vector<float>& v, std::size_t k, std::vector<float>& scratch) {
  const std::size_t n = v.size();
  const bool low = k < n / 2;
  const std::size_t rank = low ? k : n - 1 - k;  // from the nearer end
  constexpr std::size_t kSample = 64;
  if (n >= 4 * kSample && 8 * (rank + 1) <= n) {
    std::array<float, kSample> sample;
    for (std::size_t s = 0; s < kSample; ++s) sample[s] = v[s * n / kSample];
    // Twice the expected sample count beyond the k-th value, plus a margin.
    const std::size_t r = std::min(kSample - 1, 2 * (rank + 1) * kSample / n + 4);
    std::nth_element(sample.begin(), sample.begin() + std::ptrdiff_t(low ? r : kSample - 1 - r), sample.end());
    const float t = sample[low ? r : kSample - 1 - r];
    scratch.resize(n);
    std::size_t m = 0;
    bool nan = false;
    for (const float x : v) {
      scratch[m] = x;
      m += low ? x <= t : x >= t;
      nan |= x != x;
    }
    if (!nan && m >= rank + 1) {
      const auto at = scratch.begin() + std::ptrdiff_t(low ? rank : m - 1 - rank);
      std::nth_element(scratch.begin(), at, scratch.begin() + std::ptrdiff_t(m));
      return *at;
    }
  }
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

}  // namespace vsgrasp
