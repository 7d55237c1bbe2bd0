#include "vsgrasp/perception/support_plane.h"

#include <Eigen/Eigenvalues>

#include <opencv2/core/hal/intrin.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "label_runs.h"
#include "support_plane_stages.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void SupportPlaneParams::validate() const {
  const std::string what = "support plane";
  requireInRange(what, "noise_multiple", noise_multiple, kNoiseMultiple);
  requireInRange(what, "min_distance_m", min_distance_m, kMinDistanceM);
  requireInRange(what, "min_inlier_fraction", min_inlier_fraction, kMinInlierFraction);
  requireInRange(what, "iterations", iterations, kIterations);
  if (min_pixels < 1) throw Error("support plane: parameter min_pixels must be >= 1");
}

namespace support_plane_stages {

constexpr float kInf = std::numeric_limits<float>::infinity();

std::size_t pixelCount(const Region& region) {
  std::size_t n = 0;
  for (const Run& r : region) n += std::size_t(r.end - r.begin);
  return n;
}

std::vector<int> largeRegions(const Superpixels& sp, int max_pixels, std::vector<Region>& members) {
  std::vector<int> slot(sp.count + 1, -1);
  std::vector<int> labels;
  for (int label = 1; label <= sp.count; ++label)
    if (sp.pixel_count[label] > max_pixels) slot[label] = int(labels.size()), labels.push_back(label);
  if (labels.empty()) return labels;
  if (members.size() < labels.size()) members.resize(labels.size());
  for (std::size_t k = 0; k < labels.size(); ++k) members[k].clear();
  const int w = sp.labels.cols;
  for (int v = 0; v < sp.labels.rows; ++v) {
    const int* L = sp.labels.ptr<int>(v);
    for (int u = 0; u < w;) {
      const int l = L[u], begin = u;
      u = labelRunEnd(L, u + 1, w, l);
      if (l > 0 && l <= sp.count && slot[l] >= 0) members[slot[l]].push_back({v, begin, u});
    }
  }
  return labels;
}

void sampleRegion(const Cloud& cloud, const Region& region, std::vector<Eigen::Vector3f>& pts,
                  std::vector<int>& pixels) {
  const std::size_t stride = std::max<std::size_t>(1, pixelCount(region) / 2000);
  pts.clear();
  pixels.clear();
  const int w = int(cloud.width);
  std::size_t next = 0, first = 0;  // the next sample's and the run's first pixel's rank in the region
  for (const Run& r : region) {
    const std::size_t len = std::size_t(r.end - r.begin);
    for (; next < first + len; next += stride) {
      const int i = r.row * w + r.begin + int(next - first);
      if (std::isfinite(cloud[i].z)) pts.push_back(cloud[i].getVector3fMap()), pixels.push_back(i);
    }
    first += len;
  }
}

namespace {

Plane bestRansacHypothesis(const std::vector<Eigen::Vector3f>& pts, const Tolerance& tol, int iterations) {
  std::mt19937 rng(12345);  // deterministic: the same frame gives the same ROIs
  std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
  // Hypotheses are scored on every 5th point (a plane holding most of the
  // region is as clear on 400 points as on 2000), each with its tolerance.
  std::vector<Eigen::Vector4f> score;  // x, y, z, tolerance
  for (std::size_t i = 0; i < pts.size(); i += 5)
    score.emplace_back(pts[i].x(), pts[i].y(), pts[i].z(), tol.at(pts[i].z()));
  Plane best;
  std::size_t best_count = 0;
  for (int it = 0; it < iterations; ++it) {
    const Eigen::Vector3f &a = pts[pick(rng)], &b = pts[pick(rng)], &c = pts[pick(rng)];
    Eigen::Vector3f n = (b - a).cross(c - a);
    const float len = n.norm();
    if (!(len > 1e-9f)) continue;
    n /= len;
    const float d = -n.dot(a);
    std::size_t count = 0;
    for (const auto& q : score) count += std::abs(n.x() * q.x() + n.y() * q.y() + n.z() * q.z() + d) <= q.w();
    if (count > best_count) best_count = count, best = {n, d};
  }
  return best;
}

}  // namespace

Plane fitSupportPlane(const std::vector<Eigen::Vector3f>& pts, const Tolerance& tol, int iterations,
                      std::size_t& inliers) {
  Plane best = bestRansacHypothesis(pts, tol, iterations);
  inliers = 0;
  for (const auto& p : pts) inliers += std::abs(best.n.dot(p) + best.d) <= tol.at(p.z());
  // Least squares on the inliers: the normal is the smallest principal axis.
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  std::size_t m = 0;
  for (const auto& p : pts)
    if (std::abs(best.n.dot(p) + best.d) <= tol.at(p.z())) mean += p, ++m;
  if (m >= 3) {
    mean /= float(m);
    Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
    for (const auto& p : pts)
      if (std::abs(best.n.dot(p) + best.d) <= tol.at(p.z())) cov += (p - mean) * (p - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es(cov);
    best.n = es.eigenvectors().col(0);
    best.d = -best.n.dot(mean);
  }
  if (best.d < 0) best.n = -best.n, best.d = -best.d;  // camera (origin) on the positive side
  return best;
}

namespace {

// markInFront's test on pixels u..u+3 of a row: the same float operations,
// in the same order, four at a time.
inline void markInFront4(const float* z, int* l, int u, float a, float bv, float c, float d, const Tolerance& tol,
                         int cut) {
  const cv::v_float32x4 zz = cv::v_load(z + u);
  const cv::v_float32x4 uu = cv::v_setall_f32(float(u)) + cv::v_float32x4(0.0f, 1.0f, 2.0f, 3.0f);
  const cv::v_float32x4 dist =
      zz * (cv::v_setall_f32(a) * uu + cv::v_setall_f32(bv) + cv::v_setall_f32(c)) + cv::v_setall_f32(d);
  const cv::v_float32x4 t = cv::v_max(cv::v_setall_f32(tol.min_m), cv::v_setall_f32(tol.noise_m_at_1m) * zz * zz);
  const cv::v_float32x4 in_front = (cv::v_abs(zz) < cv::v_setall_f32(kInf)) & (dist > t);
  cv::v_store(l + u, cv::v_select(cv::v_reinterpret_as_s32(in_front), cv::v_setall_s32(cut), cv::v_load(l + u)));
}

}  // namespace

void markInFront(const Cloud& cloud, const cv::Mat& depth_m, const Region& region,
                 const std::vector<Eigen::Vector3f>& pts, const std::vector<int>& pixels, const Plane& plane,
                 const Tolerance& tol, int cut, int* L) {
  const int w = depth_m.cols;
  const float* Z = depth_m.ptr<float>(0);
  // On a pinhole grid X = z r(u, v) with the ray r linear in (u, v), so the
  // signed distance n.X + d = z (a u + b v + c) + d: the cut reads the depth
  // image (4 bytes a pixel) instead of the cloud (32). The line is fitted
  // on the samples and used only where it is exact.
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (std::size_t m = 0; m < pts.size(); ++m) {
    const Eigen::Vector3d a(pixels[m] % w, pixels[m] / w, 1.0);
    const double r = plane.n.cast<double>().dot(pts[m].cast<double>()) / double(pts[m].z());
    ata += a * a.transpose(), atb += a * r;
  }
  const Eigen::Vector3d abc = ata.ldlt().solve(atb);
  double worst = 0;
  for (std::size_t m = 0; m < pts.size(); ++m) {
    const double r = plane.n.cast<double>().dot(pts[m].cast<double>()) / double(pts[m].z());
    worst = std::max(worst, std::abs(abc.x() * (pixels[m] % w) + abc.y() * (pixels[m] / w) + abc.z() - r));
  }
  if (worst < 1e-4) {
    const float a = float(abc.x()), b = float(abc.y()), c = float(abc.z()), d = plane.d;
    for (const Run& r : region) {
      const float* z = Z + std::size_t(r.row) * w;
      int* l = L + std::size_t(r.row) * w;
      const float bv = b * float(r.row);
      int u = r.begin;
      for (; u + 4 <= r.end; u += 4) markInFront4(z, l, u, a, bv, c, d, tol, cut);
      for (; u < r.end; ++u)
        if (std::abs(z[u]) < kInf && z[u] * (a * float(u) + bv + c) + d > tol.at(z[u])) l[u] = cut;
    }
  } else {  // not a pinhole grid: the distance from the points themselves
    for (const Run& r : region)
      for (int i = r.row * w + r.begin; i < r.row * w + r.end; ++i) {
        const Eigen::Vector3f x = cloud[i].getVector3fMap();
        if (std::isfinite(x.z()) && plane.n.dot(x) + plane.d > tol.at(x.z())) L[i] = cut;
      }
  }
}

namespace {

// The component of `cut` pixels around `seed` (column su), depth-continuous
// between 4-neighbours: a new superpixel when it has min_pixels, else back
// to `label`. Returns 1 when it became a superpixel.
int floodCut(int seed, int su, int cut, int label, int min_pixels, const DepthEdgeParams& edges, const float* Z, int w,
             int h, Superpixels& sp) {
  struct Px {
    int i, u;  // index and column (i < w: the top row; no division per pixel)
  };
  thread_local std::vector<Px> stack;  // reused between frames: no allocation at 30 Hz
  thread_local std::vector<int> component;
  int* L = sp.labels.ptr<int>(0);
  const int last_row = (h - 1) * w, fresh = sp.count + 1;
  component.clear();
  stack.assign(1, {seed, su});
  L[seed] = fresh;
  while (!stack.empty()) {
    const Px q = stack.back();
    stack.pop_back();
    const int i = q.i, u = q.u;
    component.push_back(i);
    const float zi = Z[i], step = edges.jumpStepM(zi);
    // Never across a depth jump: objects side by side in the image, one
    // behind the other, leaked into the table together.
    auto visit = [&](int j, int uj) {
      if (L[j] == cut && std::abs(Z[j] - zi) <= step) L[j] = fresh, stack.push_back({j, uj});
    };
    if (u > 0) visit(i - 1, u - 1);
    if (u + 1 < w) visit(i + 1, u + 1);
    if (i >= w) visit(i - w, u);
    if (i < last_row) visit(i + w, u);
  }
  if (int(component.size()) < min_pixels) {
    for (int i : component) L[i] = label;  // too small: stays with the plane
    return 0;
  }
  sp.count = fresh;
  sp.pixel_count.push_back(int(component.size()));
  sp.pixel_count[label] -= int(component.size());
  return 1;
}

}  // namespace

int splitCutComponents(const cv::Mat& depth_m, const Region& region, int cut, int label, int min_pixels,
                       const DepthEdgeParams& edges, Superpixels& sp) {
  const int w = depth_m.cols, h = depth_m.rows;
  const float* Z = depth_m.ptr<float>(0);
  const int* L = sp.labels.ptr<int>(0);
  int kept = 0;
  const cv::v_int32x4 cut4 = cv::v_setall_s32(cut);
  for (const Run& r : region)
    for (int su = r.begin; su < r.end; ++su) {
      const int seed = r.row * w + su;
      if (su + 8 <= r.end && !cv::v_check_any((cv::v_load(L + seed) == cut4) | (cv::v_load(L + seed + 4) == cut4))) {
        su += 7;  // no cut pixel among these eight (most of the plane)
        continue;
      }
      if (L[seed] == cut) kept += floodCut(seed, su, cut, label, min_pixels, edges, Z, w, h, sp);
    }
  return kept;
}

}  // namespace support_plane_stages

SupportPlaneReport splitSupportPlanes(const Cloud& cloud, const cv::Mat& depth_m, int max_pixels, double sigma_z_mm,
                                      const DepthEdgeParams& edges, const SupportPlaneParams& p, Superpixels& sp) {
  using namespace support_plane_stages;
  p.validate();
  if (depth_m.type() != CV_32FC1 || depth_m.cols != int(cloud.width) || depth_m.rows != int(cloud.height))
    throw Error("support plane: the depth image must be CV_32FC1 of the cloud's size");
  SupportPlaneReport report;
  if (!p.enabled || sp.count == 0) return report;
  const Tolerance tol{float(p.min_distance_m), float(p.noise_multiple * sigma_z_mm * 1e-3)};
  // Reused between frames (one extractor per thread): no allocation at 30 Hz.
  thread_local std::vector<Region> members_of;
  thread_local std::vector<Eigen::Vector3f> pts;
  thread_local std::vector<int> sample_pixels;
  const std::vector<int> big_labels = largeRegions(sp, max_pixels, members_of);
  for (std::size_t k = 0; k < big_labels.size(); ++k) {
    const int label = big_labels[k];
    const Region& region = members_of[k];
    sampleRegion(cloud, region, pts, sample_pixels);
    if (pts.size() < 50) continue;
    std::size_t inliers = 0;
    const Plane plane = fitSupportPlane(pts, tol, p.iterations, inliers);
    if (double(inliers) < p.min_inlier_fraction * double(pts.size())) continue;
    ++report.planes;
    report.found.push_back({plane.n, plane.d, int(pixelCount(region))});
    // Cut out what stands in front of the plane, then keep its large components.
    const int cut = -label;
    markInFront(cloud, depth_m, region, pts, sample_pixels, plane, tol, cut, sp.labels.ptr<int>(0));
    report.cut_regions += splitCutComponents(depth_m, region, cut, label, p.min_pixels, edges, sp);
  }
  return report;
}

}  // namespace vsgrasp
