// Concave junctions inside superpixels (junction_split.h says what and why).
#include "vsgrasp/perception/junction_split.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "union_find.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void JunctionSplitParams::validate() const {
  const std::string what = "junction split";
  requireInRange(what, "patch_size_m", patch_size_m, kPatchSizeM);
  requireInRange(what, "min_concave_angle_deg", min_concave_angle_rad * 180.0 / M_PI, kMinConcaveAngleDeg);
  requireInRange(what, "normal_noise_multiple", normal_noise_multiple, kNormalNoiseMultiple);
  requireInRange(what, "min_concave_fraction", min_concave_fraction, kMinConcaveFraction);
  requireInRange(what, "max_band_fraction", max_band_fraction, kMaxBandFraction);
  requireInRange(what, "max_internal_concave_fraction", max_internal_concave_fraction, kMaxInternalConcaveFraction);
  if (min_pixels < 1) throw Error(what + ": min_pixels must be >= 1, got " + std::to_string(min_pixels));
}

namespace {

// One cell's pixels of the superpixel at its centre.
struct Patch {
  int label = 0;  // 0: no patch
  int n = 0;      // pixels
  Eigen::Vector3f x = Eigen::Vector3f::Zero(), normal = Eigen::Vector3f::Zero();
  float sigma_angle = 0;  // rad, noise of the angle between this patch and a neighbour
  bool band = false;      // has a concave connection
  int part = -1;
};

struct PatchGrid {
  int cell = 8, gw = 0, gh = 0;
  std::vector<Patch> p;
  std::vector<char> concave_right, concave_down;  // per patch: its connection to the next cell
};

// Sums over a patch's points, centred on its first point (float sums of
// centimetre offsets lose nothing; of metres at 1 m they would).
struct Moments {
  int n = 0;
  float rx = 0, ry = 0, rz = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  void add(float x, float y, float z) {
    if (n++ == 0) rx = x, ry = y, rz = z;
    x -= rx, y -= ry, z -= rz;
    sx += x, sy += y, sz += z;
    sxx += x * x, sxy += x * y, sxz += x * z, syy += y * y, syz += y * z, szz += z * z;
  }
};

// Patches of the eligible superpixels: least-squares planes of each cell
// whose centre pixel belongs to one.
void fitPatches(const Cloud& cloud, const int* L, const std::vector<char>& eligible, float sigma_z_m, float focal_px,
                PatchGrid& g) {
  const int w = int(cloud.width), h = int(cloud.height), c = g.cell, min_n = std::max(6, c * c / 4);
  g.p.assign(std::size_t(g.gw * g.gh), Patch{});
  for (int gy = 0; gy < g.gh; ++gy)
    for (int gx = 0; gx < g.gw; ++gx) {
      const int l = L[std::min(gy * c + c / 2, h - 1) * w + std::min(gx * c + c / 2, w - 1)];
      if (l <= 0 || !eligible[std::size_t(l)]) continue;
      Moments m;
      for (int y = gy * c; y < std::min(h, gy * c + c); ++y)
        for (int x = gx * c, i = y * w + x; x < std::min(w, gx * c + c); ++x, ++i)
          if (L[i] == l) {
            const PointT& q = cloud[std::size_t(i)];
            if (std::isfinite(q.z)) m.add(q.x, q.y, q.z);
          }
      if (m.n < min_n) continue;
      const float inv = 1.f / float(m.n);
      const Eigen::Vector3f mean(m.sx * inv, m.sy * inv, m.sz * inv);
      Eigen::Matrix3f cov;
      cov << m.sxx * inv, m.sxy * inv, m.sxz * inv, m.sxy * inv, m.syy * inv, m.syz * inv, m.sxz * inv, m.syz * inv,
          m.szz * inv;
      cov -= mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es;
      es.computeDirect(cov);
      Patch& p = g.p[std::size_t(gy * g.gw + gx)];
      p.label = l;
      p.n = m.n;
      p.x = Eigen::Vector3f(m.rx, m.ry, m.rz) + mean;
      p.normal = es.eigenvectors().col(0);
      if (p.normal.dot(p.x) > 0) p.normal = -p.normal;  // outward: towards the camera at the origin
      const float z = p.x.z(), width_m = float(c) * z / focal_px;
      p.sigma_angle = float(2.0 * std::sqrt(12.0)) * sigma_z_m * z * z / (width_m * std::sqrt(float(m.n)));
    }
}

// Concave connections (Stein et al.: (n1 - n2) . (x1 - x2) < 0) beyond the
// angle tolerance; both ends join the band.
int markConcave(const JunctionSplitParams& prm, PatchGrid& g) {
  g.concave_right.assign(g.p.size(), 0);
  g.concave_down.assign(g.p.size(), 0);
  int links = 0;
  auto judge = [&](std::size_t a, std::size_t b) {
    Patch &pa = g.p[a], &pb = g.p[b];
    if (pa.label == 0 || pa.label != pb.label) return false;
    if ((pa.normal - pb.normal).dot(pa.x - pb.x) >= 0) return false;  // convex or flat
    const float angle = std::acos(std::clamp(pa.normal.dot(pb.normal), -1.f, 1.f));
    const float tol = std::max(float(prm.min_concave_angle_rad),
                               float(prm.normal_noise_multiple) * 0.5f * (pa.sigma_angle + pb.sigma_angle));
    if (angle <= tol) return false;
    pa.band = pb.band = true;
    ++links;
    return true;
  };
  for (int gy = 0; gy < g.gh; ++gy)
    for (int gx = 0; gx < g.gw; ++gx) {
      const std::size_t k = std::size_t(gy * g.gw + gx);
      if (gx + 1 < g.gw) g.concave_right[k] = judge(k, k + 1);
      if (gy + 1 < g.gh) g.concave_down[k] = judge(k, k + std::size_t(g.gw));
    }
  return links;
}

// The 4-neighbours of patch k with the same label, and whether the
// connection is concave.
template <typename F>
void forNeighbours(const PatchGrid& g, int k, F&& f) {
  const int gx = k % g.gw, gy = k / g.gw, l = g.p[std::size_t(k)].label;
  auto visit = [&](int j, bool concave) {
    if (g.p[std::size_t(j)].label == l) f(j, concave);
  };
  if (gx + 1 < g.gw) visit(k + 1, g.concave_right[std::size_t(k)]);
  if (gx > 0) visit(k - 1, g.concave_right[std::size_t(k - 1)]);
  if (gy + 1 < g.gh) visit(k + g.gw, g.concave_down[std::size_t(k)]);
  if (gy > 0) visit(k - g.gw, g.concave_down[std::size_t(k - g.gw)]);
}

// Parts: components of the non-band patches, grown breadth first into the
// band through non-concave connections, then joined where their common
// boundary is mostly not concave. Returns each patch's part root (-1: none).
std::vector<int> findParts(const JunctionSplitParams& prm, PatchGrid& g) {
  const int n = int(g.p.size());
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> queue;
  for (int k = 0; k < n; ++k) {
    Patch& p = g.p[std::size_t(k)];
    if (p.label == 0 || p.band) continue;
    p.part = k;
    queue.push_back(k);
    forNeighbours(g, k, [&](int j, bool) {
      if (!g.p[std::size_t(j)].band) unionFindJoin(parent, k, j);
    });
  }
  for (std::size_t q = 0; q < queue.size(); ++q) {  // grow into the band
    const int k = queue[q];
    forNeighbours(g, k, [&](int j, bool concave) {
      Patch& pj = g.p[std::size_t(j)];
      if (concave || pj.part >= 0) return;
      pj.part = g.p[std::size_t(k)].part;
      queue.push_back(j);
    });
  }
  std::map<std::pair<int, int>, std::pair<int, int>> boundary;  // (part, part) -> (concave, all)
  for (int k = 0; k < n; ++k) {
    const int a = g.p[std::size_t(k)].part;
    if (a < 0) continue;
    forNeighbours(g, k, [&](int j, bool concave) {
      const int b = g.p[std::size_t(j)].part;
      if (b < 0 || j < k) return;
      const int ra = unionFindRoot(parent, a), rb = unionFindRoot(parent, b);
      if (ra == rb) return;
      auto& [cc, all] = boundary[{std::min(ra, rb), std::max(ra, rb)}];
      cc += concave, ++all;
    });
  }
  for (const auto& [pair, counts] : boundary)
    if (double(counts.first) < prm.min_concave_fraction * double(counts.second))
      unionFindJoin(parent, pair.first, pair.second);
  std::vector<int> root(std::size_t(n), -1);
  for (int k = 0; k < n; ++k)
    if (g.p[std::size_t(k)].part >= 0) root[std::size_t(k)] = unionFindRoot(parent, g.p[std::size_t(k)].part);
  return root;
}

// New labels per part root: the largest part of each superpixel keeps its
// label; other object-like parts (at least min_pixels, at most
// max_internal_concave_fraction of the connections between their own patches
// concave: a bowl's inside is concave all over, an object's surface only
// where it meets another) get new ones; the rest stay with the superpixel.
std::map<int, int> relabelParts(const PatchGrid& g, const std::vector<int>& root, const JunctionSplitParams& prm,
                                Superpixels& sp, JunctionSplitReport& report) {
  struct Part {
    int pixels = 0, links = 0, concave = 0;  // connections between its own patches
  };
  std::map<int, std::map<int, Part>> parts_by_label;  // label -> root -> part
  for (int k = 0; k < int(g.p.size()); ++k) {
    const int r = root[std::size_t(k)];
    if (r < 0) continue;
    Part& part = parts_by_label[g.p[std::size_t(k)].label][r];
    part.pixels += g.p[std::size_t(k)].n;
    forNeighbours(g, k, [&](int j, bool concave) {
      if (j > k && root[std::size_t(j)] == r) ++part.links, part.concave += concave;
    });
  }
  std::map<int, std::pair<int, int>> band_by_label;  // label -> (band patches, patches)
  for (std::size_t k = 0; k < g.p.size(); ++k) {
    const Patch& p = g.p[k];
    if (p.label) band_by_label[p.label].first += p.band, ++band_by_label[p.label].second;
  }
  std::map<int, int> label_of_root;
  for (const auto& entry : parts_by_label) {
    const int label = entry.first;
    const std::map<int, Part>& parts = entry.second;  // named: a lambda below captures it
    std::vector<int> objects;                         // roots of object-like parts, largest first
    for (const auto& [r, part] : parts)
      if (part.pixels >= prm.min_pixels && part.concave <= prm.max_internal_concave_fraction * part.links)
        objects.push_back(r);
    const auto [band, patches] = band_by_label[label];
    if (objects.size() < 2 || band > prm.max_band_fraction * patches) continue;
    std::sort(objects.begin(), objects.end(), [&](int a, int b) { return parts.at(a).pixels > parts.at(b).pixels; });
    ++report.split_superpixels;
    for (std::size_t k = 1; k < objects.size(); ++k) {
      label_of_root[objects[k]] = ++sp.count;
      ++report.new_superpixels;
    }
  }
  return label_of_root;
}

// Each pixel of a split superpixel takes the label of its cell's part, or of
// the nearest (3D) patch of its superpixel among the 3 x 3 cells around.
// Only the cells around the split superpixels' patches are visited.
void relabelPixels(const Cloud& cloud, const PatchGrid& g, const std::vector<int>& root,
                   const std::map<int, int>& label_of_root, Superpixels& sp) {
  const int w = int(cloud.width), h = int(cloud.height), c = g.cell;
  std::vector<int> new_label(g.p.size(), 0);  // per patch: 0 = keeps its superpixel's
  std::vector<char> split(std::size_t(sp.count + 1), 0), visit(g.p.size(), 0);
  for (std::size_t k = 0; k < g.p.size(); ++k)
    if (root[k] >= 0)
      if (auto it = label_of_root.find(root[k]); it != label_of_root.end()) new_label[k] = it->second;
  for (std::size_t k = 0; k < g.p.size(); ++k)
    if (new_label[k]) split[std::size_t(g.p[k].label)] = 1;
  for (int k = 0; k < int(g.p.size()); ++k)
    if (g.p[std::size_t(k)].label > 0 && split[std::size_t(g.p[std::size_t(k)].label)])
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = k % g.gw + dx, ny = k / g.gw + dy;
          if (nx >= 0 && ny >= 0 && nx < g.gw && ny < g.gh) visit[std::size_t(ny * g.gw + nx)] = 1;
        }
  sp.pixel_count.resize(std::size_t(sp.count + 1), 0);
  int* L = sp.labels.ptr<int>(0);
  for (int cell = 0; cell < int(g.p.size()); ++cell) {
    if (!visit[std::size_t(cell)]) continue;
    const int gx = cell % g.gw, gy = cell / g.gw;
    for (int y = gy * c; y < std::min(h, gy * c + c); ++y)
      for (int x = gx * c; x < std::min(w, gx * c + c); ++x) {
        int& l = L[y * w + x];
        if (l <= 0 || l >= int(split.size()) || !split[std::size_t(l)]) continue;
        const Eigen::Vector3f q = cloud[std::size_t(y * w + x)].getVector3fMap();
        int best = -1;
        float best_d = INFINITY;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = gx + dx, ny = gy + dy;
            if (nx < 0 || ny < 0 || nx >= g.gw || ny >= g.gh) continue;
            const int k = ny * g.gw + nx;
            const Patch& p = g.p[std::size_t(k)];
            if (p.label != l || root[std::size_t(k)] < 0) continue;
            const float d = (dx == 0 && dy == 0) ? -1.f : (p.x - q).squaredNorm();
            if (d < best_d) best_d = d, best = k;
          }
        if (best < 0 || new_label[std::size_t(best)] == 0) continue;
        --sp.pixel_count[std::size_t(l)];
        l = new_label[std::size_t(best)];
        ++sp.pixel_count[std::size_t(l)];
      }
  }
}

// The median depth of the candidates' pixels (every 4th row and column): the
// patches are patch_size_m wide there.
float candidateDepth(const Cloud& cloud, const Superpixels& sp, const std::vector<char>& eligible) {
  std::vector<float> z;
  const int w = int(cloud.width), h = int(cloud.height);
  const int* L = sp.labels.ptr<int>(0);
  for (int y = 0; y < h; y += 4)
    for (int x = 0; x < w; x += 4) {
      const int l = L[y * w + x];
      if (l > 0 && eligible[std::size_t(l)] && std::isfinite(cloud[std::size_t(y * w + x)].z))
        z.push_back(cloud[std::size_t(y * w + x)].z);
    }
  if (z.empty()) return 1.f;
  std::nth_element(z.begin(), z.begin() + std::ptrdiff_t(z.size() / 2), z.end());
  return z[z.size() / 2];
}

}  // namespace

JunctionSplitReport splitJunctions(const Cloud& cloud, double focal_px, int max_candidate_pixels,
                                   double sigma_z_mm_at_1m, const JunctionSplitParams& prm, Superpixels& sp) {
  JunctionSplitReport report;
  if (!prm.enabled || sp.count == 0) return report;
  if (!(focal_px > 0)) throw Error("junction split: the focal length must be > 0, got " + std::to_string(focal_px));
  std::vector<char> eligible(std::size_t(sp.count + 1), 0);
  bool any = false;
  for (int l = 1; l <= sp.count; ++l) {
    const int n = sp.pixel_count[std::size_t(l)];
    any |= eligible[std::size_t(l)] = n >= 2 * prm.min_pixels && n <= max_candidate_pixels;
  }
  if (!any) return report;
  PatchGrid g;
  g.cell = std::max(4, int(std::lround(prm.patch_size_m * focal_px / candidateDepth(cloud, sp, eligible))));
  g.gw = (int(cloud.width) + g.cell - 1) / g.cell;
  g.gh = (int(cloud.height) + g.cell - 1) / g.cell;
  fitPatches(cloud, sp.labels.ptr<int>(0), eligible, float(sigma_z_mm_at_1m * 1e-3), float(focal_px), g);
  for (const Patch& p : g.p) report.patches += p.label != 0;
  report.concave_links = markConcave(prm, g);
  if (report.concave_links == 0) return report;
  const std::vector<int> root = findParts(prm, g);
  const std::map<int, int> label_of_root = relabelParts(g, root, prm, sp, report);
  if (!label_of_root.empty()) relabelPixels(cloud, g, root, label_of_root, sp);
  return report;
}

}  // namespace vsgrasp
