#include "vsgrasp/perception/part_merge.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void PartMergeParams::validate() const {
  if (!(max_gap_m >= 0.0 && max_gap_m <= 10.0))
    throw Error("part merge: parameter max_gap_m must be in [0, 10] m, got " + std::to_string(max_gap_m));
  if (min_contact_px < 1 || min_contact_px > 100000)
    throw Error("part merge: parameter min_contact_px must be in [1, 100000], got " + std::to_string(min_contact_px));
}

namespace {

int findRoot(std::vector<int>& parent, int a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}
}  // namespace

std::vector<pcl::PointIndices> mergeParts(const Cloud& cloud, const cv::Mat& depth_m, const Superpixels& sp,
                                          const DepthEdgeParams& ep, const PartMergeParams& p, const SizeBounds& b,
                                          const std::optional<Eigen::Vector3f>& up,
                                          std::vector<std::vector<int>>* groups_out) {
  p.validate();
  const int w = depth_m.cols, h = depth_m.rows;
  const int* L = sp.labels.ptr<int>(0);
  const float* Z = depth_m.ptr<float>(0);

  // Candidates: superpixels small enough to be (part of) an object, renumbered 0..m-1.
  std::vector<int> cand(sp.count + 1, -1), label_of;
  for (int l = 1; l <= sp.count; ++l)
    if (sp.pixel_count[l] <= b.max_pixels) cand[l] = int(label_of.size()), label_of.push_back(l);
  const int m = int(label_of.size());
  std::vector<pcl::PointIndices> points(m);
  for (int c = 0; c < m; ++c) points[c].indices.reserve(sp.pixel_count[label_of[c]]);
  for (int i = 0; i < w * h; ++i)
    if (L[i] && cand[L[i]] >= 0) points[cand[L[i]]].indices.push_back(i);

  std::vector<int> parent(m);
  std::iota(parent.begin(), parent.end(), 0);
  if (p.enabled && m > 1) {
    // Contacts between candidates, counted in a dense m x m table (m is small:
    // tens of regions), or a sorted key list when it is not.
    const bool dense = m <= 1024;
    std::vector<int> table(dense ? std::size_t(m) * m : 0, 0);
    std::vector<std::uint64_t> keys;
    auto touch = [&](int i, int j) {
      const int a = cand[L[j]], c = cand[L[i]];
      if (a < 0 || a == c) return;
      const float z = std::min(Z[i], Z[j]), gap = std::abs(Z[i] - Z[j]);
      if (gap > ep.jumpStepM(z) && !(p.across_jumps && gap <= p.max_gap_m)) return;
      const int lo = std::min(a, c), hi = std::max(a, c);
      if (dense)
        ++table[std::size_t(lo) * m + hi];
      else
        keys.push_back(std::uint64_t(lo) << 32 | std::uint64_t(hi));
    };
    // Parts face each other across the contour band that separated them:
    // look one pixel and one band width away, along rows and columns.
    const int band = 2 * ep.k1_px + ep.contour_dilation_px;
    for (int c = 0; c < m; ++c)
      for (const auto i : points[c].indices) {
        const int u = i % w, v = i / w;
        if (u + 1 < w && L[i + 1]) touch(i, i + 1);
        if (v + 1 < h && L[i + w]) touch(i, i + w);
        if (u + band < w && !L[i + 1] && L[i + band]) touch(i, i + band);
        if (v + band < h && !L[i + w] && L[i + band * w]) touch(i, i + band * w);
      }
    std::vector<std::pair<int, std::pair<int, int>>> pairs;
    if (dense) {
      for (int a = 0; a < m; ++a)
        for (int c = a + 1; c < m; ++c)
          if (table[std::size_t(a) * m + c] >= p.min_contact_px) pairs.push_back({table[std::size_t(a) * m + c], {a, c}});
    } else {
      std::sort(keys.begin(), keys.end());
      for (std::size_t i = 0; i < keys.size();) {
        std::size_t j = i;
        while (j < keys.size() && keys[j] == keys[i]) ++j;
        if (int(j - i) >= p.min_contact_px) pairs.push_back({int(j - i), {int(keys[i] >> 32), int(keys[i] & 0xffffffffu)}});
        i = j;
      }
    }
    std::sort(pairs.begin(), pairs.end(), [](const auto& x, const auto& y) { return x.first > y.first; });

    std::vector<int> pixels(m);
    std::vector<std::vector<int>> members(m);
    for (int c = 0; c < m; ++c) pixels[c] = int(points[c].indices.size()), members[c] = {c};
    std::vector<Eigen::Vector3f> xyz;
    // The union's size from an even subsample: its percentiles are as good
    // to a fraction of a millimetre and the cost stays flat.
    auto unionFits = [&](int ra, int rb) {
      xyz.clear();
      const std::size_t stride = std::max<std::size_t>(1, std::size_t(pixels[ra] + pixels[rb]) / kShapeSamples);
      for (int root : {ra, rb})
        for (int c : members[root])
          for (std::size_t k = 0; k < points[c].indices.size(); k += stride) {
            const PointT& pt = cloud[points[c].indices[k]];
            if (std::isfinite(pt.z)) xyz.emplace_back(pt.x, pt.y, pt.z);
          }
      const RegionShape s = measureShape(xyz, up);
      return s.width_m <= b.max_width_m && s.height_m <= b.max_height_m;
    };
    for (const auto& [count, ab] : pairs) {
      const int ra = findRoot(parent, ab.first), rb = findRoot(parent, ab.second);
      if (ra == rb || pixels[ra] + pixels[rb] > b.max_pixels) continue;
      // A small fragment (under a tenth of the union) barely changes its
      // size: join it without measuring.
      const bool fragment = 10 * std::min(pixels[ra], pixels[rb]) < pixels[ra] + pixels[rb];
      if (!fragment && !unionFits(ra, rb)) continue;
      parent[rb] = ra;
      pixels[ra] += pixels[rb];
      members[ra].insert(members[ra].end(), members[rb].begin(), members[rb].end());
      members[rb].clear();
    }
  }

  // One cluster per root, in pixel order.
  std::vector<int> cluster_of(m, -1);
  std::vector<pcl::PointIndices> clusters;
  std::vector<std::vector<int>> groups;
  for (int c = 0; c < m; ++c) {
    const int r = findRoot(parent, c);
    if (cluster_of[r] < 0) {
      cluster_of[r] = int(clusters.size());
      clusters.emplace_back();
      groups.emplace_back();
    }
    groups[cluster_of[r]].push_back(label_of[c]);
    auto& dst = clusters[cluster_of[r]].indices;
    if (dst.empty()) {
      dst.swap(points[c].indices);
    } else {  // each part is in pixel order: merge, no sort
      const auto mid = dst.insert(dst.end(), points[c].indices.begin(), points[c].indices.end());
      std::inplace_merge(dst.begin(), mid, dst.end());
    }
  }
  if (groups_out) *groups_out = std::move(groups);
  return clusters;
}

}  // namespace vsgrasp
