#include "vsgrasp/clouds/intrinsics_estimation.h"

#include <cmath>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

namespace {
// Ordinary least squares of y = a * x + b, accumulated in double.
struct LineFit {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  void add(double x, double y) {
    n += 1;
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    syy += y * y;
  }
  double det() const { return n * sxx - sx * sx; }
  double slope() const { return (n * sxy - sx * sy) / det(); }
  double offset() const { return (sy - slope() * sx) / n; }
  double rms() const {
    const double a = slope(), b = offset();
    // sum (y - a x - b)^2 expanded
    const double sse = syy + a * a * sxx + n * b * b - 2 * a * sxy - 2 * b * sy + 2 * a * b * sx;
    return std::sqrt(std::max(0.0, sse / n));
  }
};

// `point(u, v)` gives the pixel's point (anything with x, y, z).
template <typename PointAt>
IntrinsicsEstimate fitGrid(int w, int h, const PointAt& point, const std::string& what) {
  LineFit fu, fv;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const auto& p = point(u, v);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || p.z <= 0.f) continue;
      fu.add(double(p.x) / p.z, u);
      fv.add(double(p.y) / p.z, v);
    }
  // The spread test rejects degenerate grids (one column or row) where the
  // slope is undefined; relative to n^2 so it does not depend on cloud size.
  if (fu.n < 100 || fu.det() <= 1e-12 * fu.n * fu.n || fv.det() <= 1e-12 * fv.n * fv.n)
    throw Error(what + ": too few valid points spread over rows and columns to estimate intrinsics (" +
                std::to_string(std::size_t(fu.n)) + " valid)");
  IntrinsicsEstimate e;
  e.intrinsics.width = w;
  e.intrinsics.height = h;
  e.intrinsics.fx = fu.slope();
  e.intrinsics.cx = fu.offset();
  e.intrinsics.fy = fv.slope();
  e.intrinsics.cy = fv.offset();
  e.intrinsics.distortion_model = "none";
  e.rms_u_px = fu.rms();
  e.rms_v_px = fv.rms();
  e.points_used = std::size_t(fu.n);
  if (!(e.intrinsics.fx > 0) || !(e.intrinsics.fy > 0))
    throw Error(what + ": XYZ grid is not a pinhole projection (estimated fx=" + std::to_string(e.intrinsics.fx) +
                ", fy=" + std::to_string(e.intrinsics.fy) + ")");
  return e;
}
}  // namespace

IntrinsicsEstimate estimateIntrinsics(const Cloud& cloud, const std::string& what) {
  requireOrganized(cloud, what);
  const int w = int(cloud.width);
  return fitGrid(
      w, int(cloud.height), [&](int u, int v) -> const PointT& { return cloud[pixelToIndex(u, v, w)]; }, what);
}

IntrinsicsEstimate estimateIntrinsics(const cv::Mat& xyz, const std::string& what) {
  if (xyz.type() != CV_32FC3 || xyz.rows < 2)
    throw Error(what + ": intrinsics need an organised XYZ grid (height > 1)");
  return fitGrid(
      xyz.cols, xyz.rows, [&](int u, int v) -> const cv::Point3f& { return xyz.at<cv::Point3f>(v, u); }, what);
}

}  // namespace vsgrasp
