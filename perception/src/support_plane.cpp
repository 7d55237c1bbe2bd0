#include "vsgrasp/perception/support_plane.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>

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

std::vector<int> largeRegions(const Superpixels& sp, int max_pixels, std::vector<std::vector<int>>& members) {
  std::vector<int> slot(sp.count + 1, -1);
  std::vector<int> labels;
  for (int label = 1; label <= sp.count; ++label)
    if (sp.pixel_count[label] > max_pixels) slot[label] = int(labels.size()), labels.push_back(label);
  if (labels.empty()) return labels;
  if (members.size() < labels.size()) members.resize(labels.size());
  for (std::size_t k = 0; k < labels.size(); ++k) members[k].clear(), members[k].reserve(sp.pixel_count[labels[k]]);
  const int* L = sp.labels.ptr<int>(0);
  const int n = sp.labels.cols * sp.labels.rows;
  for (int i = 0; i < n; ++i)
    if (L[i] > 0 && slot[L[i]] >= 0) members[slot[L[i]]].push_back(i);
  return labels;
}

void sampleRegion(const Cloud& cloud, const std::vector<int>& region, std::vector<Eigen::Vector3f>& pts,
                  std::vector<int>& pixels) {
  const std::size_t stride = std::max<std::size_t>(1, region.size() / 2000);
  pts.clear();
  pixels.clear();
  for (std::size_t m = 0; m < region.size(); m += stride)
    if (std::isfinite(cloud[region[m]].z))
      pts.push_back(cloud[region[m]].getVector3fMap()), pixels.push_back(region[m]);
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

void markInFront(const Cloud& cloud, const cv::Mat& depth_m, const std::vector<int>& region,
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
    for (const int i : region) {
      const float z = Z[i];
      if (std::isfinite(z) && z * (a * float(i % w) + b * float(i / w) + c) + d > tol.at(z)) L[i] = cut;
    }
  } else {  // not a pinhole grid: the distance from the points themselves
    for (const int i : region) {
      const Eigen::Vector3f x = cloud[i].getVector3fMap();
      if (std::isfinite(x.z()) && plane.n.dot(x) + plane.d > tol.at(x.z())) L[i] = cut;
    }
  }
}

int splitCutComponents(const cv::Mat& depth_m, const std::vector<int>& region, int cut, int label, int min_pixels,
                       const DepthEdgeParams& edges, Superpixels& sp) {
  const int w = depth_m.cols, h = depth_m.rows;
  const float* Z = depth_m.ptr<float>(0);
  int* L = sp.labels.ptr<int>(0);
  thread_local std::vector<int> stack, component;  // reused between frames: no allocation at 30 Hz
  int kept = 0;
  for (const int seed : region) {
    if (L[seed] != cut) continue;
    const int fresh = sp.count + 1;
    component.clear();
    stack.assign(1, seed);
    L[seed] = fresh;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      component.push_back(i);
      const int u = i % w, v = i / w;
      const float zi = Z[i], step = edges.jumpStepM(zi);
      // Never across a depth jump: objects side by side in the image, one
      // behind the other, leaked into the table together.
      for (int j : {u > 0 ? i - 1 : -1, u + 1 < w ? i + 1 : -1, v > 0 ? i - w : -1, v + 1 < h ? i + w : -1})
        if (j >= 0 && L[j] == cut && std::abs(Z[j] - zi) <= step) L[j] = fresh, stack.push_back(j);
    }
    if (int(component.size()) >= min_pixels) {
      sp.count = fresh;
      sp.pixel_count.push_back(int(component.size()));
      sp.pixel_count[label] -= int(component.size());
      ++kept;
    } else {
      for (int i : component) L[i] = label;  // too small: stays with the plane
    }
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
  thread_local std::vector<std::vector<int>> members_of;
  thread_local std::vector<Eigen::Vector3f> pts;
  thread_local std::vector<int> sample_pixels;
  const std::vector<int> big_labels = largeRegions(sp, max_pixels, members_of);
  for (std::size_t k = 0; k < big_labels.size(); ++k) {
    const int label = big_labels[k];
    const std::vector<int>& region = members_of[k];
    sampleRegion(cloud, region, pts, sample_pixels);
    if (pts.size() < 50) continue;
    std::size_t inliers = 0;
    const Plane plane = fitSupportPlane(pts, tol, p.iterations, inliers);
    if (double(inliers) < p.min_inlier_fraction * double(pts.size())) continue;
    ++report.planes;
    // Cut out what stands in front of the plane, then keep its large components.
    const int cut = -label;
    markInFront(cloud, depth_m, region, pts, sample_pixels, plane, tol, cut, sp.labels.ptr<int>(0));
    report.cut_regions += splitCutComponents(depth_m, region, cut, label, p.min_pixels, edges, sp);
  }
  return report;
}

}  // namespace vsgrasp
