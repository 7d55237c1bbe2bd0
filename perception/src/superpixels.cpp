#include "vsgrasp/perception/superpixels.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "union_find.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void SuperpixelParams::validate() const {
  if (connectivity != 4 && connectivity != 8)
    throw Error("superpixels: parameter connectivity must be 4 or 8, got " + std::to_string(connectivity));
  if (restore_band_px < 0 || restore_band_px > 32)
    throw Error("superpixels: parameter restore_band_px must be in [0, 32], got " + std::to_string(restore_band_px));
}

namespace {

struct Run {
  int row, begin, end;  // [begin, end) on `row`
};

// The first u' >= u with f[u'] != value (w if none); f holds 0 or 1. Eight
// pixels at a time: free space and contours come in long runs; in the block
// that ends the run, the lowest differing byte (little-endian: the first
// pixel) is found from the bits, without a loop over bytes.
int skipWhile(const uchar* f, int u, int w, uchar value) {
  const std::uint64_t all = value ? 0x0101010101010101ull : 0;
  for (std::uint64_t block; u + 8 <= w; u += 8) {
    std::memcpy(&block, f + u, 8);
    if (block != all) return u + __builtin_ctzll(block ^ all) / 8;
  }
  while (u < w && f[u] == value) ++u;
  return u;
}

// The first u' >= u with c[u'] != 0 (w if none), as skipWhile.
int nextNonZero(const uchar* c, int u, int w) {
  for (std::uint64_t block; u + 8 <= w; u += 8) {
    std::memcpy(&block, c + u, 8);
    if (block) return u + __builtin_ctzll(block) / 8;
  }
  while (u < w && !c[u]) ++u;
  return u;
}

// Connected components of valid, non-contour pixels by run-length union-find:
// free space is a few large regions, so rows hold few runs and this is several
// times faster than per-pixel labelling. Labels 1..count in raster order of
// each component's first run; returns count.
int labelFreeSpace(const cv::Mat& valid, const cv::Mat& contour, int connectivity, cv::Mat& labels,
                   std::vector<int>& area) {
  const int w = valid.cols, h = valid.rows;
  thread_local std::vector<Run> runs;
  thread_local std::vector<int> row_start, parent;
  runs.clear();
  row_start.assign(h + 1, 0);
  thread_local std::vector<uchar> free_px;  // 1 = valid and not contour, one row
  free_px.resize(w);
  uchar* f = free_px.data();
  for (int v = 0; v < h; ++v) {
    row_start[v] = int(runs.size());
    const uchar* a = valid.ptr<uchar>(v);
    const uchar* c = contour.ptr<uchar>(v);
    for (int u = 0; u < w; ++u) f[u] = (a[u] != 0) & (c[u] == 0);
    int u = 0;
    while (u < w) {
      u = skipWhile(f, u, w, 0);
      if (u == w) break;
      const int b = u;
      u = skipWhile(f, u, w, 1);
      runs.push_back({v, b, u});
    }
  }
  row_start[h] = int(runs.size());
  const int n = int(runs.size());
  parent.resize(n);
  for (int i = 0; i < n; ++i) parent[i] = i;
  const int reach = connectivity == 8 ? 1 : 0;  // diagonal neighbours touch too
  for (int v = 1; v < h; ++v) {
    int i = row_start[v - 1], j = row_start[v];
    const int i_end = row_start[v], j_end = row_start[v + 1];
    while (i < i_end && j < j_end) {
      const Run &a = runs[i], &b = runs[j];
      if (a.begin < b.end + reach && b.begin < a.end + reach) {
        unionFindJoin(parent, i, j);
      }
      (a.end < b.end) ? ++i : ++j;
    }
  }
  area.assign(1, 0);
  thread_local std::vector<int> label_of_root, run_label;
  label_of_root.assign(n, 0);
  run_label.resize(n);
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const int r = unionFindRoot(parent, i);
    if (!label_of_root[r]) label_of_root[r] = ++count, area.push_back(0);
    run_label[i] = label_of_root[r];
    area[run_label[i]] += runs[i].end - runs[i].begin;
  }
  labels.create(h, w, CV_32SC1);
  for (int v = 0; v < h; ++v) {  // every pixel written once: the runs and the zeros between them
    int* row = labels.ptr<int>(v);
    int u = 0;
    for (int i = row_start[v]; i < row_start[v + 1]; ++i) {
      std::fill(row + u, row + runs[i].begin, 0);
      std::fill(row + runs[i].begin, row + runs[i].end, run_label[i]);
      u = runs[i].end;
    }
    std::fill(row + u, row + w, 0);
  }
  return count;
}

// Breadth-first growth, one ring per step, into valid contour pixels. The
// first ring is found in raster order, and a pixel it labels counts as
// labelled for the pixels after it.
void restoreBand(const cv::Mat& depth_m, const DepthEdgeImages& edges, const DepthEdgeParams& ep, int steps,
                 Superpixels& sp) {
  struct Px {
    int i, u;  // index and column: the row is never needed (i < w is the top row)
  };
  const int w = depth_m.cols, h = depth_m.rows, last_row = (h - 1) * w;
  // Sized by hand (a push_back per pixel was a tenth of this stage): n_next
  // entries of `next` are in use.
  thread_local std::vector<Px> frontier, next;
  std::size_t n_frontier = 0, n_next = 0;
  int* L = sp.labels.ptr<int>(0);
  const float* Z = depth_m.ptr<float>(0);
  const uchar* V = edges.valid.ptr<uchar>(0);
  const uchar* C = edges.dilated_contours.ptr<uchar>(0);
  auto grow = [&](int i, int j, int uj) {  // from labelled i into unlabelled j?
    if (L[j] || !V[j]) return;
    const float zi = Z[i];
    if (std::abs(Z[j] - zi) > ep.jumpStepM(zi)) return;  // never across a jump
    L[j] = L[i];
    ++sp.pixel_count[L[i]];
    if (n_next == next.size()) next.resize(2 * next.size() + 4096);
    next[n_next++] = {j, uj};
  };
  for (int v = 0; v < h; ++v)
    for (int u = nextNonZero(C + v * w, 0, w); u < w; u = nextNonZero(C + v * w, u + 1, w)) {  // contour pixels
      const int j = v * w + u;
      if (!V[j] || L[j]) continue;
      for (int i : {u > 0 ? j - 1 : -1, u + 1 < w ? j + 1 : -1, v > 0 ? j - w : -1, v + 1 < h ? j + w : -1})
        if (i >= 0 && L[i] > 0) {
          grow(i, j, u);
          if (L[j]) break;
        }
    }
  frontier.swap(next), std::swap(n_frontier, n_next);
  for (int step = 1; step < steps && n_frontier > 0; ++step) {
    n_next = 0;
    for (std::size_t k = 0; k < n_frontier; ++k) {
      const int i = frontier[k].i, u = frontier[k].u;
      if (u > 0) grow(i, i - 1, u - 1);
      if (u + 1 < w) grow(i, i + 1, u + 1);
      if (i >= w) grow(i, i - w, u);
      if (i < last_row) grow(i, i + w, u);
    }
    frontier.swap(next), std::swap(n_frontier, n_next);
  }
}

}  // namespace

void segmentSuperpixels(const cv::Mat& depth_m, const DepthEdgeImages& edges, const DepthEdgeParams& ep,
                        const SuperpixelParams& p, Superpixels& sp) {
  p.validate();
  if (sp.labels.u && sp.labels.u->refcount > 1) sp.labels.release();
  sp.count = labelFreeSpace(edges.valid, edges.dilated_contours, p.connectivity, sp.labels, sp.pixel_count);

  if (p.restore_band_px > 0 && sp.count > 0) restoreBand(depth_m, edges, ep, p.restore_band_px, sp);
}

}  // namespace vsgrasp
