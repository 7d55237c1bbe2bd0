#include <Eigen/Eigenvalues>

#include <algorithm>

#include "tail_order_statistic.h"
#include "vsgrasp/perception/roi.h"

namespace vsgrasp {

namespace {
// Spread between the kExtentTailPercent-th and (100 - it)-th percentiles of the projections on `dir`.
float robustExtent(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& dir, std::vector<float>& buf) {
  buf.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) buf[i] = pts[i].dot(dir);
  const std::size_t lo = buf.size() * kExtentTailPercent / 100, hi = buf.size() - 1 - lo;
  thread_local std::vector<float> scratch;
  const float a = tailOrderStatistic(buf, lo, scratch);
  return tailOrderStatistic(buf, hi, scratch) - a;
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
    // The six distinct sums of the symmetric scatter matrix (d_i d_j is d_j d_i exactly).
    double sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
    for (const auto& p : pts) {
      const Eigen::Vector3d d = p.cast<double>() - mean;
      sxx += d.x() * d.x(), sxy += d.x() * d.y(), sxz += d.x() * d.z();
      syy += d.y() * d.y(), syz += d.y() * d.z(), szz += d.z() * d.z();
    }
    Eigen::Matrix3d cov;
    cov << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, szz;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    s.axis = es.eigenvectors().col(2).cast<float>();  // largest eigenvalue
    if (s.axis.y() > 0) s.axis = -s.axis;             // point "up" in the image (optical y is down)
  }
  // Across = perpendicular to the axis and to the line of sight: the silhouette width.
  Eigen::Vector3f across = s.axis.cross(s.centroid);
  if (across.norm() < 1e-6f) across = s.axis.unitOrthogonal();
  across.normalize();
  thread_local std::vector<float> buf;  // reused: no allocation per region
  s.height_m = robustExtent(pts, s.axis, buf);
  s.width_m = robustExtent(pts, across, buf);
  return s;
}

}  // namespace vsgrasp
