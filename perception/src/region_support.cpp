// What each ROI stands on (region_support.h says what and why).
#include "vsgrasp/perception/region_support.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "tail_order_statistic.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

const char* toString(SupportKind k) {
  switch (k) {
    case SupportKind::Unknown:
      return "unknown";
    case SupportKind::Plane:
      return "plane";
    case SupportKind::Region:
      return "region";
    case SupportKind::Hidden:
      return "hidden";
    case SupportKind::None:
      return "none";
    case SupportKind::Below:
      return "below";
  }
  return "?";
}

void RegionSupportParams::validate() const {
  const std::string what = "region support";
  requireInRange(what, "tolerance_m", tolerance_m, kToleranceM);
  requireInRange(what, "noise_multiple", noise_multiple, kNoiseMultiple);
  requireInRange(what, "max_plane_tilt_deg", max_plane_tilt_rad * 180.0 / M_PI, kMaxPlaneTiltDeg);
  requireInRange(what, "probe_px", probe_px, kProbePx);
  requireInRange(what, "min_hidden_fraction", min_hidden_fraction, kMinHiddenFraction);
  requireInRange(what, "max_flat_tilt_deg", max_flat_tilt_rad * 180.0 / M_PI, kMaxFlatTiltDeg);
}

namespace {

// Heights of a region above a plane: its bottom and top (0.5th and 98th
// percentiles: a leaning box touches the plane along one edge only, on an even subsample) and its median depth.
struct Heights {
  float bottom = 0, top = 0, z = 1;
};

Heights measureHeights(const Cloud& cloud, const pcl::Indices& idx, const FoundPlane& plane) {
  Heights out;
  if (idx.empty()) return out;
  thread_local std::vector<float> h, z;  // reused: no allocation per region
  h.clear(), z.clear();
  const std::size_t step = std::max<std::size_t>(1, idx.size() / kShapeSamples);
  for (std::size_t k = 0; k < idx.size(); k += step) {
    const PointT& p = cloud[std::size_t(idx[k])];
    h.push_back(plane.normal.dot(p.getVector3fMap()) + plane.d);
    z.push_back(p.z);
  }
  thread_local std::vector<float> scratch;
  auto rank = [](const std::vector<float>& v, double q) { return std::size_t(q * double(v.size() - 1)); };
  out.bottom = tailOrderStatistic(h, rank(h, 0.005), scratch);
  out.top = tailOrderStatistic(h, rank(h, 0.98), scratch);
  const auto mid = z.begin() + std::ptrdiff_t(rank(z, 0.5));
  std::nth_element(z.begin(), mid, z.end());
  out.z = *mid;
  return out;
}

// How far from a plane or a region's top a bottom may be and still stand
// on it, at depth z.
float supportTolerance(const RegionSupportParams& p, float sigma_z_m, float z) {
  return std::max(float(p.tolerance_m), float(p.noise_multiple) * sigma_z_m * z * z);
}

// The plane most ROIs stand on (ties: the larger); -1 when none qualifies.
// roi_heights: each ROI's heights above the chosen plane.
int choosePlane(const Cloud& cloud, const std::vector<FoundPlane>& planes, const std::optional<Eigen::Vector3f>& up,
                const std::vector<Roi>& rois, const RegionSupportParams& p, float sigma_z_m,
                std::vector<Heights>& roi_heights) {
  int best = -1, best_votes = -1;
  std::vector<Heights> h(rois.size());
  for (int k = 0; k < int(planes.size()); ++k) {
    const FoundPlane& plane = planes[std::size_t(k)];
    if (up && std::acos(std::clamp(plane.normal.dot(up->normalized()), -1.f, 1.f)) > p.max_plane_tilt_rad) continue;
    int votes = 0;
    for (std::size_t r = 0; r < rois.size(); ++r) {
      h[r] = measureHeights(cloud, rois[r].indices, plane);
      votes += std::abs(h[r].bottom) <= supportTolerance(p, sigma_z_m, h[r].z);
    }
    if (votes > best_votes || (votes == best_votes && plane.pixels > planes[std::size_t(best)].pixels))
      best = k, best_votes = votes, roi_heights = h;
  }
  return best;
}

// Whether a region lies flat: its thinnest direction (the least variance of
// its points) within max_tilt_rad of up, as a box's top seen from above, alone
// or with a strip of its sides. Its body is under what is seen, so where it
// rests may lie below its visible bottom by a thickness nothing measures.
bool liesFlat(const Cloud& cloud, const pcl::Indices& idx, const Eigen::Vector3f& up, double max_tilt_rad) {
  const std::size_t step = std::max<std::size_t>(1, idx.size() / kShapeSamples);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
  double n = 0;
  for (std::size_t k = 0; k < idx.size(); k += step) {
    const PointT& q = cloud[std::size_t(idx[k])];
    if (!std::isfinite(q.z)) continue;
    const Eigen::Vector3d x = q.getVector3fMap().cast<double>();
    sum += x, sq += x * x.transpose(), ++n;
  }
  if (n < 3) return false;
  const Eigen::Vector3d mean = sum / n;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(sq / n - mean * mean.transpose());
  return std::abs(es.eigenvectors().col(0).dot(up.cast<double>())) >= std::cos(max_tilt_rad);
}

// The bottom band's probes: a supporting region, or hidden, or nothing. A
// region lying flat (liesFlat) also rests on a grounded region lower than it
// that it borders anywhere and hides (that region's surface goes on beyond
// its border, farther away): a box lying across another.
RegionSupport probeBottom(const Cloud& cloud, const pcl::Indices& indices, int cluster, const Heights& own, float tol,
                          bool lies_flat, const FoundPlane& plane, const std::vector<int>& cluster_of,
                          const std::vector<Heights>& heights, const std::vector<char>& grounded,
                          const DepthEdgeParams& edges, const RegionSupportParams& p) {
  // Beyond the contour band (2 k1 + dilation px), which hides an object's
  // foot: the first pixels outside it.
  const int w = int(cloud.width), h = int(cloud.height), r = 2 * edges.k1_px + edges.contour_dilation_px + p.probe_px;
  std::map<int, int> region_votes;
  int probes = 0, hidden = 0, on_plane = 0;
  for (const auto i : indices) {
    const PointT& q = cloud[std::size_t(i)];
    const bool in_bottom_band = plane.normal.dot(q.getVector3fMap()) + plane.d <= own.bottom + tol;
    if (!in_bottom_band && !lies_flat) continue;
    const int u = int(i) % w, v = int(i) / w;
    for (const auto [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      // Walk outwards to the first pixel of another region, or r px.
      int j = -1, c = -1, step = 1;
      for (; step <= r; ++step) {
        const int pu = u + step * du, pv = v + step * dv;
        if (pu < 0 || pv < 0 || pu >= w || pv >= h) break;
        j = pv * w + pu, c = cluster_of[std::size_t(j)];
        if (c >= 0) break;
      }
      // Missing depth says nothing (a stereo sensor's shadow beside every object).
      if (j < 0 || c == cluster || !std::isfinite(cloud[std::size_t(j)].z)) continue;
      const PointT& pj = cloud[std::size_t(j)];
      const bool lies_on = lies_flat && c >= 0 && grounded[std::size_t(c)] &&
                           heights[std::size_t(c)].top < own.bottom &&
                           pj.z > q.z;  // a grounded region under it, going on beyond its border
      if (!in_bottom_band) {            // a flat-lying region's border above its bottom band
        if (lies_on) ++region_votes[c];
        continue;
      }
      ++probes;
      const float jump = float(std::min(step, r)) * edges.jumpStepM(q.z);
      const float hj = plane.normal.dot(pj.getVector3fMap()) + plane.d;
      if (pj.z < q.z - jump && hj > tol) {
        ++hidden;  // something nearer standing above the plane: it may hide the foot
      } else if ((c >= 0 && grounded[std::size_t(c)] && heights[std::size_t(c)].top >= own.bottom - tol) || lies_on) {
        ++region_votes[c];  // a grounded region reaching up to its bottom, or under it
      } else if (c < 0 && std::abs(pj.z - q.z) <= jump &&
                 std::abs(plane.normal.dot(pj.getVector3fMap()) + plane.d) <= tol) {
        ++on_plane;  // its foot meets the plane beyond the band, depth-continuous: it stands there
      }
    }
  }
  RegionSupport s;
  s.bottom_m = own.bottom;
  int best_votes = 0;
  for (const auto& [c, n] : region_votes)
    if (n > best_votes) best_votes = n, s.region = c;
  s.kind = on_plane > 0                                                     ? SupportKind::Plane
           : s.region >= 0                                                  ? SupportKind::Region
           : probes > 0 && hidden >= p.min_hidden_fraction * double(probes) ? SupportKind::Hidden
                                                                            : SupportKind::None;
  if (s.kind != SupportKind::Region) s.region = -1;
  return s;
}

}  // namespace

RegionSupportReport checkRegionSupport(const Cloud& cloud, const std::vector<pcl::PointIndices>& clusters,
                                       const std::vector<FoundPlane>& planes, const std::optional<Eigen::Vector3f>& up,
                                       double sigma_z_mm_at_1m, const DepthEdgeParams& edges,
                                       const RegionSupportParams& p, std::vector<Roi>& rois,
                                       std::vector<RegionVerdict>& verdicts, std::vector<Roi>& dropped) {
  RegionSupportReport report;
  dropped.clear();
  const float sigma_z_m = float(sigma_z_mm_at_1m * 1e-3);
  std::vector<Heights> roi_heights;
  const int k = choosePlane(cloud, planes, up, rois, p, sigma_z_m, roi_heights);
  if (k < 0 || rois.empty()) return report;
  report.plane_found = true;
  report.plane = planes[std::size_t(k)];
  // Which cluster each pixel is in; kept between frames (one extractor per
  // thread) and reset pixel by pixel, not cleared whole.
  thread_local std::vector<int> cluster_of;
  if (cluster_of.size() != cloud.size()) cluster_of.assign(cloud.size(), -1);
  std::vector<Heights> heights(clusters.size());
  std::vector<char> measured(clusters.size(), 0);
  for (std::size_t r = 0; r < rois.size(); ++r) {  // a ROI of its whole cluster: measured on this plane already
    const std::size_t c = std::size_t(rois[r].cluster);
    if (c < clusters.size() && rois[r].indices == clusters[c].indices) heights[c] = roi_heights[r], measured[c] = 1;
  }
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    for (const auto i : clusters[c].indices) cluster_of[std::size_t(i)] = int(c);
    if (!measured[c]) heights[c] = measureHeights(cloud, clusters[c].indices, report.plane);
  }
  struct Reset {  // on every way out, exceptions included
    const std::vector<pcl::PointIndices>& clusters;
    ~Reset() {
      for (const auto& c : clusters)
        for (const auto i : c.indices) cluster_of[std::size_t(i)] = -1;
    }
  } reset{clusters};
  // Every candidate region's support, from the lowest up: supporters must
  // stand on something themselves (the plane, or a region below).
  std::vector<int> order(clusters.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return heights[std::size_t(a)].bottom < heights[std::size_t(b)].bottom; });
  std::vector<char> grounded(clusters.size(), 0);
  std::vector<RegionSupport> support(clusters.size());
  for (const int c : order) {
    const Heights& own = heights[std::size_t(c)];
    if (clusters[std::size_t(c)].indices.empty()) continue;
    const float tol = supportTolerance(p, sigma_z_m, own.z);
    RegionSupport& s = support[std::size_t(c)];
    if (own.bottom < -tol)
      s = {SupportKind::Below, -1, own.bottom};
    else if (own.bottom <= tol)
      s = {SupportKind::Plane, -1, own.bottom};
    else
      s = probeBottom(cloud, clusters[std::size_t(c)].indices, c, own, tol,
                      liesFlat(cloud, clusters[std::size_t(c)].indices, report.plane.normal, p.max_flat_tilt_rad),
                      report.plane, cluster_of, heights, grounded, edges, p);
    grounded[std::size_t(c)] =
        s.kind == SupportKind::Plane || s.kind == SupportKind::Region || s.kind == SupportKind::Hidden;
  }
  std::vector<Roi> kept;
  for (Roi& roi : rois) {
    roi.support = support[std::size_t(roi.cluster)];
    const bool below = roi.support.kind == SupportKind::Below, none = roi.support.kind == SupportKind::None;
    report.below += below, report.none += none;
    if (p.require_support && (below || none)) {
      verdicts[std::size_t(roi.cluster)] = below ? RegionVerdict::BelowSupport : RegionVerdict::NoSupport;
      dropped.push_back(std::move(roi));
    } else {
      kept.push_back(std::move(roi));
    }
  }
  rois = std::move(kept);
  return report;
}

}  // namespace vsgrasp
