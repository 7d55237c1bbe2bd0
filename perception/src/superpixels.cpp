#include "vsgrasp/perception/superpixels.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void SuperpixelParams::validate() const {
  if (connectivity != 4 && connectivity != 8)
    throw Error("superpixels: parameter connectivity must be 4 or 8, got " + std::to_string(connectivity));
  if (restore_band_px < 0 || restore_band_px > 32)
    throw Error("superpixels: parameter restore_band_px must be in [0, 32], got " + std::to_string(restore_band_px));
}

Superpixels segmentSuperpixels(const cv::Mat& depth_m, const DepthEdgeImages& edges, const DepthEdgeParams& ep,
                               const SuperpixelParams& p) {
  p.validate();
  Superpixels sp;
  cv::Mat free_space;  // valid and not on a contour
  cv::bitwise_and(edges.valid, ~edges.dilated_contours, free_space);
  cv::Mat stats, centroids;
  sp.count = cv::connectedComponentsWithStats(free_space, sp.labels, stats, centroids, p.connectivity, CV_32S) - 1;

  if (p.restore_band_px > 0 && sp.count > 0) {
    // Breadth-first growth, one ring per step, into valid contour pixels.
    const int w = depth_m.cols, h = depth_m.rows;
    const bool scaled = ep.mode == DepthEdgeParams::Mode::DepthScaled;
    const float t1_m = float(ep.jump_threshold_mm_px * 1e-3);
    std::vector<int> frontier, next;
    int* L = sp.labels.ptr<int>(0);
    const float* Z = depth_m.ptr<float>(0);
    const uchar* V = edges.valid.ptr<uchar>(0);
    for (int i = 0; i < w * h; ++i)
      if (L[i] > 0) {
        const int u = i % w, v = i / w;
        // Only pixels bordering an unlabelled valid pixel seed the growth.
        if ((u > 0 && !L[i - 1] && V[i - 1]) || (u + 1 < w && !L[i + 1] && V[i + 1]) ||
            (v > 0 && !L[i - w] && V[i - w]) || (v + 1 < h && !L[i + w] && V[i + w]))
          frontier.push_back(i);
      }
    for (int step = 0; step < p.restore_band_px && !frontier.empty(); ++step) {
      next.clear();
      for (int i : frontier) {
        const int u = i % w, v = i / w;
        const float zi = Z[i];
        const float limit = scaled ? t1_m * zi * zi : t1_m;  // max depth step per pixel
        auto visit = [&](int j) {
          if (L[j] || !V[j] || std::abs(Z[j] - zi) > limit) return;
          L[j] = L[i];
          next.push_back(j);
        };
        if (u > 0) visit(i - 1);
        if (u + 1 < w) visit(i + 1);
        if (v > 0) visit(i - w);
        if (v + 1 < h) visit(i + w);
      }
      frontier.swap(next);
    }
  }

  sp.pixel_count.assign(sp.count + 1, 0);
  std::vector<int> x0(sp.count + 1, INT32_MAX), y0(sp.count + 1, INT32_MAX), x1(sp.count + 1, -1), y1(sp.count + 1, -1);
  if (p.restore_band_px == 0) {
    for (int l = 1; l <= sp.count; ++l) {
      sp.pixel_count[l] = stats.at<int>(l, cv::CC_STAT_AREA);
      x0[l] = stats.at<int>(l, cv::CC_STAT_LEFT);
      y0[l] = stats.at<int>(l, cv::CC_STAT_TOP);
      x1[l] = x0[l] + stats.at<int>(l, cv::CC_STAT_WIDTH) - 1;
      y1[l] = y0[l] + stats.at<int>(l, cv::CC_STAT_HEIGHT) - 1;
    }
  } else {
    for (int v = 0; v < sp.labels.rows; ++v) {
      const int* row = sp.labels.ptr<int>(v);
      for (int u = 0; u < sp.labels.cols; ++u)
        if (const int l = row[u]) {
          ++sp.pixel_count[l];
          x0[l] = std::min(x0[l], u);
          x1[l] = std::max(x1[l], u);
          y0[l] = std::min(y0[l], v);
          y1[l] = std::max(y1[l], v);
        }
    }
  }
  sp.bbox.assign(sp.count + 1, cv::Rect());
  for (int l = 1; l <= sp.count; ++l)
    if (x1[l] >= 0) sp.bbox[l] = cv::Rect(x0[l], y0[l], x1[l] - x0[l] + 1, y1[l] - y0[l] + 1);
  return sp;
}

}  // namespace vsgrasp
