#include <Eigen/Eigenvalues>

#include <algorithm>
#include <functional>
#include <vector>

#include "vsgrasp/perception/roi.h"

namespace vsgrasp {

namespace {
// Spread between the 2nd and 98th percentiles of the projections on `dir`:
// the values at ranks lo and n - 1 - lo (those std::nth_element would give),
// from one pass that keeps the lo + 1 smallest and largest in two heaps; lo
// is 2 % of n, so most values meet only the heaps' tops.
float robustExtent(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& dir) {
  thread_local std::vector<float> smallest, largest;
  const std::size_t n = pts.size(), lo = n * 2 / 100;
  smallest.clear();
  for (std::size_t i = 0; i <= lo; ++i) smallest.push_back(pts[i].dot(dir));
  largest = smallest;
  std::make_heap(smallest.begin(), smallest.end());                       // top: the largest of them
  std::make_heap(largest.begin(), largest.end(), std::greater<float>());  // top: the smallest of them
  for (std::size_t i = lo + 1; i < n; ++i) {
    const float x = pts[i].dot(dir);
    if (x < smallest.front()) {
      std::pop_heap(smallest.begin(), smallest.end());
      smallest.back() = x;
      std::push_heap(smallest.begin(), smallest.end());
    }
    if (x > largest.front()) {
      std::pop_heap(largest.begin(), largest.end(), std::greater<float>());
      largest.back() = x;
      std::push_heap(largest.begin(), largest.end(), std::greater<float>());
    }
  }
  return largest.front() - smallest.front();
}
}  // namespace

RegionShape measureShape(const std::vector<Eigen::Vector3f>& pts, const std::optional<Eigen::Vector3f>& up) {
  RegionShape s;
  s.points = int(pts.size());
  if (pts.size() < 3) return s;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p.cast<double>();
  mean /= double(pts.size());
  s.centroid = mean.cast<float>();
  if (up) {
    s.axis = up->normalized();
  } else {
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : pts) {
      const Eigen::Vector3d d = p.cast<double>() - mean;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    s.axis = es.eigenvectors().col(2).cast<float>();  // largest eigenvalue
    if (s.axis.y() > 0) s.axis = -s.axis;             // point "up" in the image (optical y is down)
  }
  // Across = perpendicular to the axis and to the line of sight: the silhouette width.
  Eigen::Vector3f across = s.axis.cross(s.centroid);
  if (across.norm() < 1e-6f) across = s.axis.unitOrthogonal();
  across.normalize();
  s.height_m = robustExtent(pts, s.axis);
  s.width_m = robustExtent(pts, across);
  return s;
}

}  // namespace vsgrasp
