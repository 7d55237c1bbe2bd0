#pragma once
// Runs of equal labels in a label image's row (or the whole image, read as
// one row): the superpixels come in long runs, so scanning eight labels at a
// time beats a comparison per pixel. Internal to vsgrasp_perception.
#include <opencv2/core/hal/intrin.hpp>

namespace vsgrasp {

// The first u' >= u with L[u'] != l (n if none), eight labels at a time.
inline int labelRunEnd(const int* L, int u, int n, int l) {
  const cv::v_int32x4 ref = cv::v_setall_s32(l);
  for (; u + 8 <= n; u += 8)
    if (!cv::v_check_all((cv::v_load(L + u) == ref) & (cv::v_load(L + u + 4) == ref))) break;
  while (u < n && L[u] == l) ++u;
  return u;
}

}  // namespace vsgrasp
