#include "vsgrasp/perception/part_merge.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "label_runs.h"
#include "part_merge_stages.h"
#include "union_find.h"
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

namespace part_merge_stages {

namespace {
constexpr int kMinJudged = 3;
}  // namespace

Candidates selectCandidates(const Superpixels& sp, int max_pixels) {
  Candidates c;
  c.index_of.assign(sp.count + 1, -1);
  for (int l = 1; l <= sp.count; ++l)
    if (sp.pixel_count[l] <= max_pixels) c.index_of[l] = int(c.label_of.size()), c.label_of.push_back(l);
  const int m = int(c.label_of.size());
  c.points.resize(m);
  for (int k = 0; k < m; ++k) c.points[k].indices.reserve(sp.pixel_count[c.label_of[k]]);
  // Labels come in runs along the rows: one look-up and one append per run.
  const int* L = sp.labels.ptr<int>(0);
  const int n = sp.labels.cols * sp.labels.rows;
  for (int i = 0; i < n;) {
    const int l = L[i], e = labelRunEnd(L, i + 1, n, l);
    if (l && c.index_of[l] >= 0) {
      auto& dst = c.points[c.index_of[l]].indices;
      const std::size_t at = dst.size();
      dst.resize(at + std::size_t(e - i));
      std::iota(dst.begin() + std::ptrdiff_t(at), dst.end(), i);
    }
    i = e;
  }
  return c;
}

void findContacts(const PartImage& im, const Candidates& cands, const DepthEdgeParams& edges, const PartMergeParams& p,
                  std::vector<Contact>& contacts) {
  contacts.clear();
  const int* L = im.L;
  const float* Z = im.Z;
  const int w = im.w, h = im.h;
  auto touch = [&](int i, int j, int dir) {
    const int a = cands.index_of[L[j]], c = cands.index_of[L[i]];
    if (a < 0 || a == c) return;
    const float z = std::min(Z[i], Z[j]), gap = std::abs(Z[i] - Z[j]);
    const bool jump = gap > edges.jumpStepM(z);
    if (jump && !(p.across_jumps && gap <= p.max_gap_m)) return;
    const int lo = std::min(a, c), hi = std::max(a, c);
    contacts.push_back({std::uint64_t(lo) << 32 | std::uint64_t(hi), i, j, dir, jump});
  };
  const int band = 2 * edges.k1_px + edges.contour_dilation_px;
  auto allEqual8 = [](const int* q, int l) {
    bool all = true;
    for (int k = 0; k < 8; ++k) all &= q[k] == l;
    return all;
  };
  for (const pcl::PointIndices& part : cands.points) {
    const pcl::Indices& idx = part.indices;
    int row = 0, row_start = 0;  // a part's pixels come in pixel order: one division per row
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const int i = idx[k];
      if (unsigned(i - row_start) >= unsigned(w)) row = i / w, row_start = row * w;
      const int u = i - row_start, v = row;
      const int l = L[i];  // a neighbour of the same label is the same part: no contact
      // Eight pixels in a row of the part (ascending indices) whose right and
      // lower neighbours are all in it too: none of them touches anything.
      if (k + 8 <= idx.size() && idx[k + 7] == i + 7 && u + 8 < w && v + 1 < h && allEqual8(L + i + 1, l) &&
          allEqual8(L + i + w, l)) {
        k += 7;
        continue;
      }
      if (u + 1 < w && L[i + 1] && L[i + 1] != l) touch(i, i + 1, 1);
      if (v + 1 < h && L[i + w] && L[i + w] != l) touch(i, i + w, w);
      if (u + band < w && !L[i + 1] && L[i + band]) touch(i, i + band, 1);
      if (v + band < h && !L[i + w] && L[i + band * w]) touch(i, i + band * w, w);
    }
  }
  std::sort(contacts.begin(), contacts.end(), [](const Contact& x, const Contact& y) { return x.key < y.key; });
}

bool outwardNormal(const PartImage& im, int q, int label, int span, Eigen::Vector3f& n) {
  const int w = im.w, u = q % w, v = q / w;
  if (u < span || u + span >= w || v < span || v + span >= im.h) return false;
  const Cloud& cloud = im.cloud;
  for (int t : {q - span, q + span, q - span * w, q + span * w})
    if (im.L[t] != label || !std::isfinite(cloud[t].z)) return false;
  const Eigen::Vector3f tu = cloud[q + span].getVector3fMap() - cloud[q - span].getVector3fMap();
  const Eigen::Vector3f tv = cloud[q + span * w].getVector3fMap() - cloud[q - span * w].getVector3fMap();
  n = tv.cross(tu);
  const float len = n.norm();
  if (!(len > 0.0f)) return false;
  n /= len;
  if (n.dot(cloud[q].getVector3fMap()) > 0.0f) n = -n;
  return true;
}

bool contactEnds(const PartImage& im, const Contact& ct, int span, int& qi, int& qj) {
  const int w = im.w;
  qi = ct.i - (span + 1) * ct.dir, qj = ct.j + (span + 1) * ct.dir;
  if (qi < 0 || qj >= w * im.h) return false;
  return ct.dir != 1 || (qi / w == ct.i / w && qj / w == ct.j / w);  // not wrapped to another row
}

bool contactPatches(const PartImage& im, const Contact& ct, int span, int& qi, int& qj, Eigen::Vector3f& ni,
                    Eigen::Vector3f& nj) {
  return contactEnds(im, ct, span, qi, qj) && outwardNormal(im, qi, im.L[ct.i], span, ni) &&
         outwardNormal(im, qj, im.L[ct.j], span, nj);
}

int chordProfileSign(const float* Z, int qi, int qj, int dir, float tol_at_1m) {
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
  const float zc = std::min(zi, zj), tol = tol_at_1m * zc * zc;
  // Ahead and behind both beyond the noise: the profile crosses the chord, a
  // step from a nearer surface to a farther one (an occluding edge smaller than
  // a jump: a can just in front of another), not a ridge; it separates.
  if (ahead > tol) return behind > tol ? -1 : 1;
  if (behind > tol) return -1;
  return 0;
}

bool isConvexConnection(const PartImage& im, const Candidates& cands, const Contact* begin, const Contact* end,
                        const PartMergeParams& p, float sigma_z_m) {
  const int s = p.normal_span_px;
  const float cos_flat = float(std::cos(p.flat_angle_rad));
  const float tol_at_1m = float(p.chord_noise_multiple) * sigma_z_m;
  int judged = 0, convex = 0;
  for (const Contact* ct = begin; ct != end; ++ct) {
    if (ct->jump) continue;  // an occluding edge has no shared boundary to judge
    int qi, qj;
    Eigen::Vector3f ni, nj;
    if (!contactPatches(im, *ct, s, qi, qj, ni, nj) && !(s > 1 && contactPatches(im, *ct, s / 2, qi, qj, ni, nj))) {
      // No normals (a part thinner than the span): the depth profile alone,
      // where it is decisive, from beyond the thin part when candidates lie
      // there too (a speckle fragment between two objects is then judged on
      // what lies either side of it; a can's lid seen edge-on against the wall
      // behind is not).
      if (!contactEnds(im, *ct, s, qi, qj) || cands.index_of[im.L[qi]] < 0 || cands.index_of[im.L[qj]] < 0) continue;
      if (const int sign = chordProfileSign(im.Z, qi, qj, ct->dir, tol_at_1m)) ++judged, convex += sign > 0;
      continue;
    }
    ++judged;
    if (const int sign = chordProfileSign(im.Z, qi, qj, ct->dir, tol_at_1m)) {
      convex += sign > 0;
      continue;
    }
    const Eigen::Vector3f d = im.cloud[qi].getVector3fMap() - im.cloud[qj].getVector3fMap();
    convex += ni.dot(nj) >= cos_flat || (ni - nj).dot(d) > 0.0f;
  }
  // Too few measurable contacts (parts thinner than the span): no evidence
  // of a concave connection, so size decides as without require_convex.
  if (judged < kMinJudged) return true;
  return double(convex) >= p.min_convex_fraction * double(judged);
}

std::vector<ContactPair> contactPairs(const std::vector<Contact>& contacts, int min_contact_px) {
  std::vector<ContactPair> pairs;
  for (std::size_t k = 0; k < contacts.size();) {
    std::size_t e = k;
    while (e < contacts.size() && contacts[e].key == contacts[k].key) ++e;
    if (int(e - k) >= min_contact_px)
      pairs.push_back({int(e - k), int(contacts[k].key >> 32), int(contacts[k].key & 0xffffffffu), k, e});
    k = e;
  }
  std::sort(pairs.begin(), pairs.end(), [](const ContactPair& x, const ContactPair& y) { return x.count > y.count; });
  return pairs;
}

namespace {

// The growing groups of candidates: each root's pixel count and members.
struct Groups {
  std::vector<int> parent, pixels;
  std::vector<std::vector<int>> members;
};

// Whether the union of two groups fits the width and height bounds, measured
// on an even subsample: its percentiles are as good to a fraction of a
// millimetre and the cost stays flat.
bool unionFits(const Cloud& cloud, const Candidates& cands, const Groups& g, int ra, int rb, const SizeBounds& b,
               const std::optional<Eigen::Vector3f>& up, std::vector<Eigen::Vector3f>& xyz) {
  xyz.clear();
  const std::size_t stride = std::max<std::size_t>(1, std::size_t(g.pixels[ra] + g.pixels[rb]) / kShapeSamples);
  for (int root : {ra, rb})
    for (int c : g.members[root])
      for (std::size_t k = 0; k < cands.points[c].indices.size(); k += stride) {
        const PointT& pt = cloud[cands.points[c].indices[k]];
        if (std::isfinite(pt.z)) xyz.emplace_back(pt.x, pt.y, pt.z);
      }
  const RegionShape s = measureShape(xyz, up);
  return s.width_m <= b.max_width_m && s.height_m <= b.max_height_m;
}

}  // namespace

std::vector<int> mergeTouchingParts(const PartImage& im, const Candidates& cands, const std::vector<Contact>& contacts,
                                    const std::vector<ContactPair>& pairs, const PartMergeParams& p,
                                    const SizeBounds& bounds, const std::optional<Eigen::Vector3f>& up,
                                    double sigma_z_mm_at_1m) {
  const int m = int(cands.points.size());
  Groups g;
  g.parent.resize(m);
  std::iota(g.parent.begin(), g.parent.end(), 0);
  g.pixels.resize(m);
  g.members.resize(m);
  for (int c = 0; c < m; ++c) g.pixels[c] = int(cands.points[c].indices.size()), g.members[c] = {c};
  const float sigma_z_m = float(sigma_z_mm_at_1m * 1e-3);
  std::vector<Eigen::Vector3f> xyz;
  for (const ContactPair& pr : pairs) {
    const int ra = unionFindRoot(g.parent, pr.a), rb = unionFindRoot(g.parent, pr.c);
    if (ra == rb || g.pixels[ra] + g.pixels[rb] > bounds.max_pixels) continue;
    if (p.require_convex &&
        !isConvexConnection(im, cands, contacts.data() + pr.begin, contacts.data() + pr.end, p, sigma_z_m))
      continue;
    // A small fragment (under a tenth of the union) barely changes its
    // size: join it without measuring.
    const bool fragment = 10 * std::min(g.pixels[ra], g.pixels[rb]) < g.pixels[ra] + g.pixels[rb];
    if (!fragment && !unionFits(im.cloud, cands, g, ra, rb, bounds, up, xyz)) continue;
    g.parent[rb] = ra;
    g.pixels[ra] += g.pixels[rb];
    g.members[ra].insert(g.members[ra].end(), g.members[rb].begin(), g.members[rb].end());
    g.members[rb].clear();
  }
  return g.parent;
}

std::vector<pcl::PointIndices> clustersOfGroups(std::vector<int>& parent, Candidates& cands,
                                                std::vector<std::vector<int>>* groups_out) {
  const int m = int(cands.points.size());
  std::vector<int> cluster_of(m, -1);
  std::vector<pcl::PointIndices> clusters;
  std::vector<std::vector<int>> groups;
  for (int c = 0; c < m; ++c) {
    const int r = unionFindRoot(parent, c);
    if (cluster_of[r] < 0) {
      cluster_of[r] = int(clusters.size());
      clusters.emplace_back();
      groups.emplace_back();
    }
    groups[cluster_of[r]].push_back(cands.label_of[c]);
    auto& dst = clusters[cluster_of[r]].indices;
    auto& src = cands.points[c].indices;
    if (dst.empty()) {
      dst.swap(src);
    } else {  // each part is in pixel order: merge, no sort
      const auto mid = dst.insert(dst.end(), src.begin(), src.end());
      std::inplace_merge(dst.begin(), mid, dst.end());
    }
  }
  if (groups_out) *groups_out = std::move(groups);
  return clusters;
}

}  // namespace part_merge_stages

std::vector<pcl::PointIndices> mergeParts(const Cloud& cloud, const cv::Mat& depth_m, const Superpixels& sp,
                                          const DepthEdgeParams& ep, const PartMergeParams& p, const SizeBounds& b,
                                          const std::optional<Eigen::Vector3f>& up, double sigma_z_mm_at_1m,
                                          std::vector<std::vector<int>>* groups_out) {
  using namespace part_merge_stages;
  p.validate();
  Candidates cands = selectCandidates(sp, b.max_pixels);
  const int m = int(cands.points.size());
  std::vector<int> parent(m);
  std::iota(parent.begin(), parent.end(), 0);
  if (p.enabled && m > 1) {
    const PartImage im{cloud, depth_m.ptr<float>(0), sp.labels.ptr<int>(0), depth_m.cols, depth_m.rows};
    thread_local std::vector<Contact> contacts;  // reused between frames: no allocation at 30 Hz
    findContacts(im, cands, ep, p, contacts);
    parent =
        mergeTouchingParts(im, cands, contacts, contactPairs(contacts, p.min_contact_px), p, b, up, sigma_z_mm_at_1m);
  }
  return clustersOfGroups(parent, cands, groups_out);
}

}  // namespace vsgrasp
