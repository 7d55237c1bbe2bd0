#pragma once
// Runs of equal labels in a label image's row (or the whole image, read as
// one row): the superpixels come in long runs, so scanning eight labels at a
// time beats a comparison per pixel. Internal to vsgrasp_perception.
#include <opencv2/core/hal/intrin.hpp>

namespace vsgrasp {

// The first u' >= u with L[u'] != l (n if none), eight labels at a time; in
// the block that ends the run, the first differing label from the lanes'
// sign bits.
inline int labelRunEnd(const int* L, int u, int n, int l) {
  const cv::v_int32x4 ref = cv::v_setall_s32(l);
  for (; u + 8 <= n; u += 8) {
    const int same = cv::v_signmask(cv::v_load(L + u) == ref) | cv::v_signmask(cv::v_load(L + u + 4) == ref) << 4;
    if (same != 0xff) return u + __builtin_ctz(~same);
  }
  while (u < n && L[u] == l) ++u;
  return u;
}

}  // namespace vsgrasp
