#pragma once
// Figures the benchmark subcommands print.
#include <algorithm>
#include <cmath>
#include <vector>

namespace vsgrasp::cli {

// The q-quantile as the nearest-rank sample (no interpolation: a reported
// p99 or max is a time that was measured); NaN when there are none.
inline double nearestRankQuantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

}  // namespace vsgrasp::cli
