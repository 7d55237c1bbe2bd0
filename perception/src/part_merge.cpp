#include "vsgrasp/perception/part_merge.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void PartMergeParams::validate() const {
  const std::string what = "part merge";
  requireInRange(what, "max_gap_m", max_gap_m, kMaxGapM);
  requireInRange(what, "min_contact_px", min_contact_px, kMinContactPx);
  requireInRange(what, "flat_angle_rad", flat_angle_rad,
                 {kFlatAngleDeg.min * M_PI / 180.0, kFlatAngleDeg.max * M_PI / 180.0});
  requireInRange(what, "normal_span_px", normal_span_px, kNormalSpanPx);
  requireInRange(what, "chord_noise_multiple", chord_noise_multiple, kChordNoiseMultiple);
  requireInRange(what, "min_convex_fraction", min_convex_fraction, kMinConvexFraction);
}

namespace {

constexpr int kMinJudged = 3;

int findRoot(std::vector<int>& parent, int a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}
}  // namespace

std::vector<pcl::PointIndices> mergeParts(const Cloud& cloud, const cv::Mat& depth_m, const Superpixels& sp,
                                          const DepthEdgeParams& ep, const PartMergeParams& p, const SizeBounds& b,
                                          const std::optional<Eigen::Vector3f>& up, double sigma_z_mm_at_1m,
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
    // Contact pairs between candidates: i in one part, j = i + step in the
    // other, facing each other one pixel or one band width apart along rows
    // (dir 1) or columns (dir w).
    struct Contact {
      std::uint64_t key;  // lower part << 32 | higher part
      int i, j, dir;
      bool jump;
    };
    thread_local std::vector<Contact> contacts;
    contacts.clear();
    auto touch = [&](int i, int j, int dir) {
      const int a = cand[L[j]], c = cand[L[i]];
      if (a < 0 || a == c) return;
      const float z = std::min(Z[i], Z[j]), gap = std::abs(Z[i] - Z[j]);
      const bool jump = gap > ep.jumpStepM(z);
      if (jump && !(p.across_jumps && gap <= p.max_gap_m)) return;
      const int lo = std::min(a, c), hi = std::max(a, c);
      contacts.push_back({std::uint64_t(lo) << 32 | std::uint64_t(hi), i, j, dir, jump});
    };
    const int band = 2 * ep.k1_px + ep.contour_dilation_px;
    for (int c = 0; c < m; ++c)
      for (const auto i : points[c].indices) {
        const int u = i % w, v = i / w;
        if (u + 1 < w && L[i + 1]) touch(i, i + 1, 1);
        if (v + 1 < h && L[i + w]) touch(i, i + w, w);
        if (u + band < w && !L[i + 1] && L[i + band]) touch(i, i + band, 1);
        if (v + band < h && !L[i + w] && L[i + band * w]) touch(i, i + band * w, w);
      }
    std::sort(contacts.begin(), contacts.end(), [](const Contact& x, const Contact& y) { return x.key < y.key; });

    // The outward (camera-facing) unit normal at pixel q from central
    // differences within superpixel `label`; false where a tap leaves it.
    const int s = p.normal_span_px;
    auto normalWithSpan = [&](int q, int label, int span, Eigen::Vector3f& n) {
      const int u = q % w, v = q / w;
      if (u < span || u + span >= w || v < span || v + span >= h) return false;
      for (int t : {q - span, q + span, q - span * w, q + span * w})
        if (L[t] != label || !std::isfinite(cloud[t].z)) return false;
      const Eigen::Vector3f tu = cloud[q + span].getVector3fMap() - cloud[q - span].getVector3fMap();
      const Eigen::Vector3f tv = cloud[q + span * w].getVector3fMap() - cloud[q - span * w].getVector3fMap();
      n = tv.cross(tu);
      const float len = n.norm();
      if (!(len > 0.0f)) return false;
      n /= len;
      if (n.dot(cloud[q].getVector3fMap()) > 0.0f) n = -n;
      return true;
    };
    // The patches `span` + 1 px inside each part of a contact; thin parts (a
    // cylinder's silhouette band) get half the span.
    auto patches = [&](const auto& ct, int span, int& qi, int& qj, Eigen::Vector3f& ni, Eigen::Vector3f& nj) {
      qi = ct.i - (span + 1) * ct.dir, qj = ct.j + (span + 1) * ct.dir;
      if (qi < 0 || qj >= w * h) return false;
      if (ct.dir == 1 && (qi / w != ct.i / w || qj / w != ct.j / w)) return false;  // wrapped to another row
      return normalWithSpan(qi, L[ct.i], span, ni) && normalWithSpan(qj, L[ct.j], span, nj);
    };
    const float cos_flat = float(std::cos(p.flat_angle_rad));
    const float sigma_z_m = float(sigma_z_mm_at_1m * 1e-3);
    // The depth profile between the two patch centres against the chord
    // joining them (in the image, inverse depth is linear along the
    // projection of a 3D segment): +1 when the surface bulges towards the
    // camera (a convex edge or shoulder), -1 when it sinks behind the chord
    // (a concave corner or a groove between stacked objects), 0 when neither
    // departs by more than chord_noise_multiple x the depth noise.
    auto profileSign = [&](int qi, int qj, int dir) {
      const float zi = Z[qi], zj = Z[qj];
      if (!std::isfinite(zi) || !std::isfinite(zj)) return 0;
      const int n = (qj - qi) / dir;
      float ahead = 0.0f, behind = 0.0f;
      for (int k = 1; k < n; ++k) {
        const float z = Z[qi + k * dir];
        if (!std::isfinite(z)) continue;
        const float t = float(k) / float(n);
        const float chord = 1.0f / ((1.0f - t) / zi + t / zj);
        ahead = std::max(ahead, chord - z);
        behind = std::max(behind, z - chord);
      }
      const float zc = std::min(zi, zj), tol = float(p.chord_noise_multiple) * sigma_z_m * zc * zc;
      if (ahead > tol && ahead >= behind) return 1;
      if (behind > tol) return -1;
      return 0;
    };
    // Local convexity of a pair of parts over its contacts (header comment).
    auto convexConnection = [&](std::size_t begin, std::size_t end) {
      int judged = 0, convex = 0;
      for (std::size_t k = begin; k < end; ++k) {
        const Contact& ct = contacts[k];
        if (ct.jump) continue;  // an occluding edge has no shared boundary to judge
        int qi, qj;
        Eigen::Vector3f ni, nj;
        if (!patches(ct, s, qi, qj, ni, nj) && !(s > 1 && patches(ct, s / 2, qi, qj, ni, nj))) continue;
        ++judged;
        if (const int sign = profileSign(qi, qj, ct.dir)) {
          convex += sign > 0;
          continue;
        }
        const Eigen::Vector3f d = cloud[qi].getVector3fMap() - cloud[qj].getVector3fMap();
        convex += ni.dot(nj) >= cos_flat || (ni - nj).dot(d) > 0.0f;
      }
      // Too few measurable normals (parts thinner than the span): no evidence
      // of a concave connection, so size decides as without require_convex.
      if (judged < kMinJudged) return true;
      return double(convex) >= p.min_convex_fraction * double(judged);
    };

    struct Pair {
      int count, a, c;
      std::size_t begin, end;
    };
    std::vector<Pair> pairs;
    for (std::size_t k = 0; k < contacts.size();) {
      std::size_t e = k;
      while (e < contacts.size() && contacts[e].key == contacts[k].key) ++e;
      if (int(e - k) >= p.min_contact_px)
        pairs.push_back({int(e - k), int(contacts[k].key >> 32), int(contacts[k].key & 0xffffffffu), k, e});
      k = e;
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.count > y.count; });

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
    for (const Pair& pr : pairs) {
      const int ra = findRoot(parent, pr.a), rb = findRoot(parent, pr.c);
      if (ra == rb || pixels[ra] + pixels[rb] > b.max_pixels) continue;
      if (p.require_convex && !convexConnection(pr.begin, pr.end)) continue;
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
