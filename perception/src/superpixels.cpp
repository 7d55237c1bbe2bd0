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
  Px* out = next.data();  // next's storage, and its size: no thread-local look-up per pixel
  std::size_t capacity = next.size();
  int* L = sp.labels.ptr<int>(0);
  int* count = sp.pixel_count.data();
  const float* Z = depth_m.ptr<float>(0);
  const uchar* V = edges.valid.ptr<uchar>(0);
  const uchar* C = edges.dilated_contours.ptr<uchar>(0);
  // ep.jumpStepM(z) with its threshold and mode read once: the same products.
  const float jump_t = float(ep.jump_threshold_mm_px * 1e-3);
  const bool jump_fixed = ep.mode == DepthEdgeParams::Mode::Fixed;
  auto continuous = [&](int i, float zj) {  // labelled i, no jump to depth zj
    if (L[i] <= 0) return false;
    const float zi = Z[i];
    return !(std::abs(zj - zi) > (jump_fixed ? jump_t : jump_t * zi * zi));
  };
  auto label = [&](int i, int j, int uj) {  // j takes i's label and joins the next ring
    L[j] = L[i];
    ++count[L[i]];
    if (n_next == capacity) next.resize(2 * capacity + 4096), out = next.data(), capacity = next.size();
    out[n_next++] = {j, uj};
  };
  auto grow = [&](int i, int j, int uj) {  // from labelled i into unlabelled j?
    if (!L[j] && V[j] && continuous(i, Z[j])) label(i, j, uj);
  };
  for (int v = 0; v < h; ++v)
    for (int u = nextNonZero(C + v * w, 0, w); u < w; u = nextNonZero(C + v * w, u + 1, w)) {  // contour pixels
      const int j = v * w + u;
      if (!V[j] || L[j]) continue;
      const float zj = Z[j];  // the first of left, right, upper, lower neighbour it continues
      if (u > 0 && continuous(j - 1, zj))
        label(j - 1, j, u);
      else if (u + 1 < w && continuous(j + 1, zj))
        label(j + 1, j, u);
      else if (v > 0 && continuous(j - w, zj))
        label(j - w, j, u);
      else if (v + 1 < h && continuous(j + w, zj))
        label(j + w, j, u);
    }
  frontier.swap(next), std::swap(n_frontier, n_next);
  for (int step = 1; step < steps && n_frontier > 0; ++step) {
    n_next = 0;
    out = next.data(), capacity = next.size();
    const Px* ring = frontier.data();
    for (std::size_t k = 0; k < n_frontier; ++k) {
      const int i = ring[k].i, u = ring[k].u;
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
