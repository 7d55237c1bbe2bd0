#include "vsgrasp/perception/part_merge.h"

#include <algorithm>
#include <cmath>
#include <map>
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
  const int n = sp.count;
  std::vector<int> parent(n + 1);
  std::iota(parent.begin(), parent.end(), 0);

  if (p.enabled && n > 1) {
    // Depth-continuous contacts between different labels, counted per pair.
    const bool scaled = ep.mode == DepthEdgeParams::Mode::DepthScaled;
    const float t1_m = float(ep.jump_threshold_mm_px * 1e-3);
    std::map<std::pair<int, int>, int> contact;
    const int w = depth_m.cols, h = depth_m.rows;
    const int* L = sp.labels.ptr<int>(0);
    const float* Z = depth_m.ptr<float>(0);
    auto touch = [&](int i, int j) {
      const int a = L[i], c = L[j];
      if (!a || !c || a == c) return;
      const float z = std::min(Z[i], Z[j]), gap = std::abs(Z[i] - Z[j]);
      if (gap > (scaled ? t1_m * z * z : t1_m) && !(p.across_jumps && gap <= p.max_gap_m)) return;
      ++contact[{std::min(a, c), std::max(a, c)}];
    };
    // Parts face each other across the contour band that separated them:
    // look one pixel and one band width away, along rows and columns.
    const int band = 2 * ep.k1_px + ep.contour_dilation_px;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const int i = v * w + u;
        if (!L[i]) continue;
        if (u + 1 < w) touch(i, i + 1);
        if (v + 1 < h) touch(i, i + w);
        if (u + band < w && !L[i + 1]) touch(i, i + band);
        if (v + band < h && !L[i + w]) touch(i, i + band * w);
      }
    std::vector<std::pair<int, std::pair<int, int>>> pairs;
    for (const auto& [ab, c] : contact)
      if (c >= p.min_contact_px) pairs.push_back({c, ab});
    std::sort(pairs.begin(), pairs.end(), [](const auto& x, const auto& y) { return x.first > y.first; });

    // Group sizes and members, updated as groups merge.
    std::vector<int> pixels(sp.pixel_count.begin(), sp.pixel_count.end());
    std::vector<std::vector<int>> members(n + 1);
    for (int l = 1; l <= n; ++l) members[l] = {l};
    std::vector<std::vector<int>> label_points;  // filled lazily
    auto pointsOf = [&](int label) -> const std::vector<int>& {
      if (label_points.empty()) {
        label_points.resize(n + 1);
        for (int i = 0; i < w * h; ++i)
          if (L[i] && sp.pixel_count[L[i]] <= b.max_pixels) label_points[L[i]].push_back(i);
      }
      return label_points[label];
    };
    std::vector<Eigen::Vector3f> xyz;
    for (const auto& [c, ab] : pairs) {
      const int ra = findRoot(parent, ab.first), rb = findRoot(parent, ab.second);
      if (ra == rb || pixels[ra] + pixels[rb] > b.max_pixels) continue;
      xyz.clear();
      for (int root : {ra, rb})
        for (int l : members[root])
          for (int i : pointsOf(l)) {
            const PointT& pt = cloud[i];
            if (std::isfinite(pt.z)) xyz.emplace_back(pt.x, pt.y, pt.z);
          }
      const RegionShape s = measureShape(xyz, up);
      if (s.width_m > b.max_width_m || s.height_m > b.max_height_m) continue;
      parent[rb] = ra;
      pixels[ra] += pixels[rb];
      members[ra].insert(members[ra].end(), members[rb].begin(), members[rb].end());
      members[rb].clear();
    }
  }

  // One cluster per root, points in pixel order.
  std::vector<int> cluster_of(n + 1, -1);
  std::vector<pcl::PointIndices> clusters;
  std::vector<std::vector<int>> groups;
  for (int l = 1; l <= n; ++l) {
    const int r = findRoot(parent, l);
    if (cluster_of[r] < 0) {
      cluster_of[r] = int(clusters.size());
      clusters.emplace_back();
      groups.emplace_back();
    }
    cluster_of[l] = cluster_of[r];
    groups[cluster_of[l]].push_back(l);
  }
  std::vector<int> size(clusters.size(), 0);
  for (int l = 1; l <= n; ++l) size[cluster_of[l]] += sp.pixel_count[l];
  for (std::size_t c = 0; c < clusters.size(); ++c) clusters[c].indices.reserve(size[c]);
  const int* L = sp.labels.ptr<int>(0);
  const int total = int(sp.labels.total());
  for (int i = 0; i < total; ++i)
    if (L[i]) clusters[cluster_of[L[i]]].indices.push_back(i);
  if (groups_out) *groups_out = std::move(groups);
  return clusters;
}

}  // namespace vsgrasp
