#include "vsgrasp/clouds/synthetic_scene.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace vsgrasp {

namespace {

struct Hit {
  double t = std::numeric_limits<double>::infinity();  // depth along the optical axis
  int label = -1;
  cv::Vec3b bgr{0, 0, 0};
};

cv::Vec3b shade(const SceneMaterial& m, double a, double b) {
  if (!m.texture.empty()) {
    auto wrap = [](double x, double period) { return x - period * std::floor(x / period); };
    const int u =
        std::min(m.texture.cols - 1, int(wrap(a, m.texture_size_m.width) / m.texture_size_m.width * m.texture.cols));
    const int v =
        std::min(m.texture.rows - 1, int(wrap(-b, m.texture_size_m.height) / m.texture_size_m.height * m.texture.rows));
    return m.texture.at<cv::Vec3b>(v, u);
  }
  if (m.checker_m <= 0.0) return m.bgr;
  const long ia = long(std::floor(a / m.checker_m)), ib = long(std::floor(b / m.checker_m));
  return ((ia + ib) & 1) ? m.bgr2 : m.bgr;
}

// Two orthonormal vectors spanning the plane orthogonal to n.
void basis(const Eigen::Vector3d& n, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  e1 = (std::abs(n.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX()).cross(n).normalized();
  e2 = n.cross(e1);
}

// Ray o + t d (d scaled so t is the optical-axis depth).
void castPlane(const ScenePlane& p, int label, const Eigen::Vector3d& o, const Eigen::Vector3d& d, Hit& hit) {
  const Eigen::Vector3d n = p.normal.normalized();
  const double den = d.dot(n);
  if (std::abs(den) < 1e-12) return;
  const double t = (p.point - o).dot(n) / den;
  if (t <= 1e-9 || t >= hit.t) return;
  Eigen::Vector3d e1, e2;
  basis(n, e1, e2);
  const Eigen::Vector3d q = o + t * d - p.point;
  hit = {t, label, shade(p.material, q.dot(e1), q.dot(e2))};
}

void castBox(const SceneBox& b, int label, const Eigen::Vector3d& o, const Eigen::Vector3d& d, Hit& hit) {
  const Eigen::Isometry3d inv = b.pose.inverse();
  const Eigen::Vector3d lo = inv * o, ld = inv.linear() * d;
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  int axis = -1;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(ld[i]) < 1e-12) {
      if (std::abs(lo[i]) > b.half_extents[i]) return;
      continue;
    }
    double a = (-b.half_extents[i] - lo[i]) / ld[i], c = (b.half_extents[i] - lo[i]) / ld[i];
    if (a > c) std::swap(a, c);
    if (a > t0) {
      t0 = a;
      axis = i;
    }
    t1 = std::min(t1, c);
  }
  if (t0 > t1 || t0 <= 1e-9 || t0 >= hit.t) return;
  const Eigen::Vector3d q = lo + t0 * ld;
  const int i1 = (axis + 1) % 3, i2 = (axis + 2) % 3;
  hit = {t0, label, shade(b.material, q[i1], q[i2])};
}

void castCylinder(const SceneCylinder& c, int label, const Eigen::Vector3d& o, const Eigen::Vector3d& d, Hit& hit) {
  const Eigen::Vector3d a = c.axis.normalized();
  Eigen::Vector3d e1, e2;
  basis(a, e1, e2);
  const Eigen::Vector3d rel = o - c.base;
  const Eigen::Vector3d lo(rel.dot(e1), rel.dot(e2), rel.dot(a)), ld(d.dot(e1), d.dot(e2), d.dot(a));
  const double r = c.radius_m;
  auto accept = [&](double t, bool side) {
    if (t <= 1e-9 || t >= hit.t) return;
    const Eigen::Vector3d q = lo + t * ld;
    const double u = side ? std::atan2(q.y(), q.x()) * r : q.x();
    const double v = side ? q.z() : q.y();
    hit = {t, label, shade(c.material, u, v)};
  };
  // Side: x^2 + y^2 = (r + k z)^2 with 0 <= z <= h, k the taper (0: a cylinder).
  const double r_top = c.top_radius_m < 0 ? r : c.top_radius_m;
  const double k = (r_top - r) / c.height_m;
  const double rz0 = r + k * lo.z();  // the radius at the ray origin's height
  const double A = ld.x() * ld.x() + ld.y() * ld.y() - k * k * ld.z() * ld.z();
  const double B = 2 * (lo.x() * ld.x() + lo.y() * ld.y() - k * ld.z() * rz0);
  const double C = lo.x() * lo.x() + lo.y() * lo.y() - rz0 * rz0;
  std::vector<double> roots;
  if (std::abs(A) > 1e-15) {
    const double disc = B * B - 4 * A * C;
    if (disc >= 0) {
      const double s = std::sqrt(disc);
      roots = {(-B - s) / (2 * A), (-B + s) / (2 * A)};
      if (roots[0] > roots[1]) std::swap(roots[0], roots[1]);
    }
  } else if (std::abs(B) > 1e-15) {
    roots = {-C / B};
  }
  for (double t : roots) {
    const double z = lo.z() + t * ld.z();
    if (z >= 0 && z <= c.height_m && t > 1e-9 && r + k * z >= 0) {
      accept(t, true);
      break;  // the nearer valid side hit hides the far one
    }
  }
  // Caps.
  if (std::abs(ld.z()) > 1e-15)
    for (const auto& [zc, rc] : {std::pair{0.0, r}, std::pair{c.height_m, r_top}}) {
      const double t = (zc - lo.z()) / ld.z();
      const Eigen::Vector3d q = lo + t * ld;
      if (q.x() * q.x() + q.y() * q.y() <= rc * rc) accept(t, false);
    }
}

template <typename Fn>
void castAll(const SyntheticScene& s, const PinholeIntrinsics& k, const Eigen::Isometry3d& T, Fn&& fn) {
  const Eigen::Vector3d o = T.translation();
  const Eigen::Matrix3d R = T.linear();
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d d = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      Hit hit;
      int label = 0;
      for (const auto& p : s.planes) castPlane(p, label++, o, d, hit);
      for (const auto& b : s.boxes) castBox(b, label++, o, d, hit);
      for (const auto& c : s.cylinders) castCylinder(c, label++, o, d, hit);
      fn(u, v, hit);
    }
}

}  // namespace

RgbdFrame SyntheticScene::render(const PinholeIntrinsics& k, const Eigen::Isometry3d& T, double max_range_m) const {
  RgbdFrame f = makeEmptyFrame(k);
  f.T_base_camera = T;
  f.pose_known = true;
  castAll(*this, k, T, [&](int u, int v, const Hit& h) {
    if (h.label >= 0 && h.t <= max_range_m) {
      f.depth.at<float>(v, u) = float(h.t);
      f.color.at<cv::Vec3b>(v, u) = h.bgr;
    }
  });
  return f;
}

cv::Mat SyntheticScene::labels(const PinholeIntrinsics& k, const Eigen::Isometry3d& T, double max_range_m) const {
  cv::Mat out(k.height, k.width, CV_32SC1, cv::Scalar(-1));
  castAll(*this, k, T, [&](int u, int v, const Hit& h) {
    if (h.label >= 0 && h.t <= max_range_m) out.at<int>(v, u) = h.label;
  });
  return out;
}

cv::Mat makeLabelTexture(unsigned seed, int w, int h) {
  cv::RNG rng(seed);
  const cv::Scalar base(rng.uniform(120, 255), rng.uniform(120, 255), rng.uniform(120, 255));
  cv::Mat img(h, w, CV_8UC3, base);
  auto colour = [&] { return cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)); };
  cv::rectangle(img, cv::Rect(0, h / 3, w, h / 3), colour(), cv::FILLED);  // a band, as on most labels
  for (int i = 0; i < 90; ++i) {
    const cv::Point c(rng.uniform(0, w), rng.uniform(0, h));
    const int r = rng.uniform(4, std::max(5, h / 8));
    switch (i % 3) {
      case 0:
        cv::circle(img, c, r, colour(), cv::FILLED, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(img, cv::Rect(c.x, c.y, r * 2, r), colour(), cv::FILLED);
        break;
      default:
        cv::line(img, c, c + cv::Point(rng.uniform(-3 * r, 3 * r), rng.uniform(-r, r)), colour(), 3, cv::LINE_AA);
    }
  }
  return img;
}

Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // optical y points down in the image
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

PinholeIntrinsics defaultSyntheticIntrinsics() { return kinectDefaultIntrinsics(); }

SyntheticScene demoTableScene() {
  SyntheticScene s;
  s.planes.push_back({{0, 0, 0}, {0, 0, 1}, {{170, 190, 205}, 0.10, {150, 170, 185}}});  // table top
  s.planes.push_back({{1.3, 0, 0}, {-1, 0, 0}, {{210, 215, 220}, 0.0, {}}});             // wall
  SceneBox box;
  box.pose.translation() = Eigen::Vector3d(0.50, 0.22, 0.06);
  box.pose.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  box.half_extents = {0.08, 0.05, 0.06};
  box.material = {{60, 160, 220}, 0.03, {30, 90, 160}};
  s.boxes.push_back(box);
  s.cylinders.push_back({{0.55, 0.0, 0.0}, {0, 0, 1}, 0.035, 0.23, {{200, 120, 40}, 0.02, {240, 240, 240}}});
  s.cylinders.push_back({{0.45, -0.20, 0.0}, {0, 0, 1}, 0.033, 0.122, {{40, 40, 200}, 0.015, {230, 230, 230}}});
  return s;
}

Eigen::Isometry3d demoCameraPose() { return lookAt({-0.10, 0.0, 0.60}, {0.55, 0.0, 0.05}); }

}  // namespace vsgrasp
