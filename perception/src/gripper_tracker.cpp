// Gripper tracking; also the one explicit instantiation of FingerSpaceFilter.
#include "vsgrasp/perception/gripper_tracker.h"

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include <chrono>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/perception/impl/finger_space_filter.hpp"

namespace vsgrasp {

template class FingerSpaceFilter<pcl::PointXYZRGBA>;
template class FingerSpaceFilter<pcl::PointXYZRGB>;

std::array<Eigen::Vector3d, 8> FingerSpace::corners() const {
  std::array<Eigen::Vector3d, 8> c;
  for (int i = 0; i < 8; ++i)
    c[i] = {(i & 1) ? max.x() : min.x(), (i & 2) ? max.y() : min.y(), (i & 4) ? max.z() : min.z()};
  return c;
}

FingerSpace fingerSpace(const FingerGeometry& g, int finger) {
  if (finger != 1 && finger != 2) throw Error("finger space: finger must be 1 or 2, got " + std::to_string(finger));
  auto positive = [](double v, const char* name) {
    if (!(v > 0)) throw Error(std::string("finger space: ") + name + " must be > 0, got " + std::to_string(v));
  };
  positive(g.gripper_width_m, "gripper width g_w");
  positive(g.finger_width_m, "finger width f_w");
  positive(g.finger_thickness_m, "finger thickness f_t");
  positive(g.finger_length_m, "finger length f_l");
  if (!(g.max_error_m >= 0)) throw Error("finger space: epsilon must be >= 0, got " + std::to_string(g.max_error_m));
  const double s = finger == 1 ? -1.0 : 1.0, e = g.max_error_m;
  FingerSpace E;
  E.min = {(s * g.gripper_width_m - g.finger_width_m) / 2 - e, -g.finger_thickness_m / 2 - e, -g.finger_length_m - e};
  E.max = {(s * g.gripper_width_m + g.finger_width_m) / 2 + e, g.finger_thickness_m / 2 + e, e};
  return E;
}

void GripperTrackerParams::validate() const {
  if (max_intensity < 0 || max_intensity > 255) throw Error("gripper tracking: max_intensity must be in [0, 255]");
  if (min_finger_pixels < 1) throw Error("gripper tracking: min_finger_pixels must be >= 1");
  if (!(finger_distance_tolerance_m > 0 && measurement_std_m > 0 && acceleration_std_m_s2 > 0 &&
        failure_inflation >= 1 && initial_std_m > 0))
    throw Error("gripper tracking: tolerances and noise levels must be > 0, failure_inflation >= 1");
  if (!(search_growth_m_s >= 0 && max_search_margin_m > 0))
    throw Error("gripper tracking: search_growth_m_s must be >= 0 and max_search_margin_m > 0");
}

GripperTrackerParams parseGripperTrackerParams(const ConfigNode& s) {
  GripperTrackerParams p;
  p.max_intensity = s.integer("max_intensity", 0, 255);
  p.min_finger_pixels = s.integer("min_finger_pixels", 1, 100000);
  p.finger_distance_tolerance_m = s.number("finger_distance_tolerance_m", 0.001, 0.2);
  p.measurement_std_m = s.number("measurement_std_m", 1e-4, 0.2);
  p.acceleration_std_m_s2 = s.number("acceleration_std_m_s2", 1e-3, 100);
  p.failure_inflation = s.number("failure_inflation", 1.0, 100);
  p.initial_std_m = s.number("initial_std_m", 1e-3, 1.0);
  p.search_growth_m_s = s.number("search_growth_m_s", 0.0, 1.0);
  p.max_search_margin_m = s.number("max_search_margin_m", 0.001, 0.5);
  s.rejectUnknownKeys();
  return p;
}

GripperTrackerParams loadGripperTrackerParams(const std::string& path) {
  return loadGripperTrackerParams(ConfigNode::loadFile(path));
}

GripperTrackerParams loadGripperTrackerParams(const ConfigNode& root) {
  return parseGripperTrackerParams(root.child("gripper"));
}

Eigen::Vector3d visibleBoxCentroidOffset(const Eigen::Matrix3d& axes, const Eigen::Vector3d& half_extents,
                                         const Eigen::Vector3d& towards_camera) {
  // Face pair i: area 4 h_j h_k, centre h_i n from the box centre, projected area area * (n . v).
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double weight = 0;
  for (int i = 0; i < 3; ++i) {
    const double area = 4 * half_extents[(i + 1) % 3] * half_extents[(i + 2) % 3];
    const double c = axes.col(i).dot(towards_camera);
    const double n_sign = c >= 0 ? 1.0 : -1.0;  // the face of the pair that faces the camera
    const double w = area * std::abs(c);
    sum += w * n_sign * half_extents[i] * axes.col(i);
    weight += w;
  }
  return weight > 0 ? Eigen::Vector3d(sum / weight) : Eigen::Vector3d::Zero();
}

double GripperDetector::searchMargin(double unseen_s) const {
  return std::max(g_.max_error_m,
                  std::min(p_.max_search_margin_m, g_.max_error_m + p_.search_growth_m_s * std::max(0.0, unseen_s)));
}

FingerGeometry fingerGeometry(const GripperGeometry& g, double opening_m) {
  FingerGeometry fg;
  fg.gripper_width_m = opening_m + g.finger_width_m;
  fg.finger_width_m = g.finger_width_m;
  fg.finger_thickness_m = g.finger_thickness_m;
  fg.finger_length_m = g.finger_length_m;
  fg.max_error_m = g.max_error_m;
  return fg;
}

Eigen::Vector3d graspCentreInGripper(const GripperGeometry& g) { return {0, 0, -g.finger_length_m / 2}; }

GripperDetector::GripperDetector(const GripperTrackerParams& p, const GripperGeometry& g) : p_(p), g_(g) {
  p_.validate();
  filter_.setMaxIntensity(p_.max_intensity);
}

FingerDetection GripperDetector::finger(const pcl::PointCloud<pcl::PointXYZRGBA>& cloud, const pcl::Indices& candidates,
                                        int width) {
  FingerDetection f;
  f.candidate_pixels = int(candidates.size());
  if (candidates.empty()) return f;
  // Flood fill of the binary image over the candidates' bounding box; keep the largest superpixel.
  int u0 = width, v0 = int(cloud.height), u1 = -1, v1 = -1;
  for (const auto i : candidates) {
    const int u = int(i) % width, v = int(i) / width;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  cv::Mat mask = cv::Mat::zeros(v1 - v0 + 1, u1 - u0 + 1, CV_8UC1);
  for (const auto i : candidates) mask.at<uchar>(int(i) / width - v0, int(i) % width - u0) = 255;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int l = 1; l < n; ++l)
    if (stats.at<int>(l, cv::CC_STAT_AREA) > best_area) best = l, best_area = stats.at<int>(l, cv::CC_STAT_AREA);
  f.pixels = best_area;
  if (best_area < p_.min_finger_pixels) return f;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<double> along;  // coordinate along z_G (fingertips at -f_l)
  const Eigen::Vector3d z_G = gripper_axes_in_camera_.col(2);
  for (const auto i : candidates) {
    if (labels.at<int>(int(i) / width - v0, int(i) % width - u0) != best) continue;
    const Eigen::Vector3d p = cloud[i].getVector3fMap().cast<double>();
    sum += p;
    along.push_back(p.dot(z_G));
  }
  f.position_in_camera = sum / best_area;
  f.detected = true;
  if (!p_.correct_seen_faces) return f;  // the paper: the average of the remaining pixels
  // Only the faces towards the camera are seen, so the mean sits up to half the
  // finger's width or thickness towards the camera (~5 mm from the sim's mount).
  const Eigen::Vector3d half(g_.finger_width_m / 2, g_.finger_thickness_m / 2, g_.finger_length_m / 2);
  f.position_in_camera -= visibleBoxCentroidOffset(gripper_axes_in_camera_, half, -f.position_in_camera.normalized());
  // The palm hides the finger roots, so the mean of what is seen sits towards
  // the tips. The tips are seen: place the centre f_l / 2 behind them instead.
  // The 5th percentile is robust to a stray point but lies 5 % of the seen length
  // inside the tip (points spread evenly along the finger): step back by that.
  const std::size_t k = along.size() / 20, k95 = along.size() - 1 - k;
  std::nth_element(along.begin(), along.begin() + k95, along.end());
  const double q95 = along[k95];
  std::nth_element(along.begin(), along.begin() + k, along.begin() + k95);
  const double q5 = along[k], tip = q5 - (q95 - q5) * 0.05 / 0.90;
  const double centre_along = tip + g_.finger_length_m / 2;
  f.position_in_camera += z_G * (centre_along - f.position_in_camera.dot(z_G));
  return f;
}

GripperObservation GripperDetector::detect(const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr& input,
                                           const PinholeIntrinsics& k, const Eigen::Isometry3d& T_cg, double opening_m,
                                           GripperDebug* debug, double margin_m) {
  if (!input) throw Error("gripper detector: no input cloud");
  const pcl::PointCloud<pcl::PointXYZRGBA>& cloud = *input;
  const auto t0 = std::chrono::steady_clock::now();
  GripperObservation o;
  FingerGeometry fg = fingerGeometry(g_, opening_m);
  const bool searching = margin_m > g_.max_error_m;
  if (searching) fg.max_error_m = margin_m;
  filter_.setInputCloud(input);
  filter_.setIntrinsics(k);
  filter_.setGripperPose(T_cg);
  gripper_axes_in_camera_ = T_cg.linear();
  for (int i = 0; i < 2; ++i) {
    filter_.setSpace(fg, i + 1);
    filter_.setDebug(debug ? &debug->fingers[i] : nullptr);
    pcl::Indices idx;
    filter_.filter(idx);
    o.fingers[i] = finger(cloud, idx, int(cloud.width));
  }
  // The grasp centre relative to finger i, in the camera frame (beta_t in the paper).
  const Eigen::Vector3d centre_G = graspCentreInGripper(g_);
  auto beta = [&](int i) {
    const double s = i == 0 ? -1.0 : 1.0;
    return Eigen::Vector3d(T_cg.linear() * (centre_G - Eigen::Vector3d(s * fg.gripper_width_m / 2, 0, centre_G.z())));
  };
  const bool a = o.fingers[0].detected, b = o.fingers[1].detected;
  if (a && b) {
    const double d = (o.fingers[0].position_in_camera - o.fingers[1].position_in_camera).norm();
    if (std::abs(d - fg.gripper_width_m) <= p_.finger_distance_tolerance_m)
      o.gripper_in_camera = 0.5 * (o.fingers[0].position_in_camera + o.fingers[1].position_in_camera);
    else
      o.failure = "finger distance " + std::to_string(int(std::lround(1000 * d))) + " mm, expected " +
                  std::to_string(int(std::lround(1000 * fg.gripper_width_m))) + " mm";
  } else if (searching && (a || b)) {
    // With the wide margin one finger's space may hold the other finger: not enough.
    o.failure = "searching: one finger only";
  } else if (a || b) {
    const int i = a ? 0 : 1;
    o.gripper_in_camera = o.fingers[i].position_in_camera + beta(i);
  } else {
    o.failure = "no finger detected";
  }
  o.time_ms = msSince(t0);
  return o;
}

void PointKalmanFilter::reset(const Eigen::Vector3d& p, double t) {
  x_.setZero();
  x_.head<3>() = p;
  P_.setZero();
  P_.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * p_.initial_std_m * p_.initial_std_m;
  P_.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * 0.01;  // (0.1 m/s)^2
  t_ = t;
  initialised_ = true;
}

void PointKalmanFilter::predict(double t) {
  if (!initialised_) throw Error("gripper Kalman filter: predict() before reset()");
  const double dt = std::max(0.0, t - t_);
  t_ = std::max(t_, t);
  if (dt == 0) return;
  Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Identity();
  F.topRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * dt;
  // Discrete white-noise acceleration.
  const double q = p_.acceleration_std_m_s2 * p_.acceleration_std_m_s2;
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  Q.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * q * dt * dt * dt * dt / 4;
  Q.topRightCorner<3, 3>() = Q.bottomLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * q * dt * dt * dt / 2;
  Q.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * q * dt * dt;
  x_ = F * x_;
  P_ = F * P_ * F.transpose() + Q;
}

void PointKalmanFilter::update(const Eigen::Vector3d& z) {
  if (!initialised_) throw Error("gripper Kalman filter: update() before reset()");
  Eigen::Matrix<double, 3, 6> H = Eigen::Matrix<double, 3, 6>::Zero();
  H.leftCols<3>().setIdentity();
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * p_.measurement_std_m * p_.measurement_std_m;
  const Eigen::Matrix3d S = H * P_ * H.transpose() + R;
  const Eigen::Matrix<double, 6, 3> K = P_ * H.transpose() * S.inverse();
  x_ += K * (z - H * x_);
  P_ = (Eigen::Matrix<double, 6, 6>::Identity() - K * H) * P_;
  P_ = 0.5 * (P_ + P_.transpose());
}

void PointKalmanFilter::failure() {
  if (!initialised_) return;
  P_ *= p_.failure_inflation;
  // Without measurements the constant-velocity assumption has no support: a
  // velocity kept through a long gap would carry the estimate (and the camera
  // that follows it) away from a gripper that has stopped.
  x_.tail<3>() *= 0.5;
  // Bounded: a lost track is "unknown within a metre", not a number that overflows.
  const double cap = 1.0;
  if (P_.trace() > cap) P_ *= cap / P_.trace();
}

double PointKalmanFilter::uncertainty_m() const {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(positionCovariance());
  return std::sqrt(std::max(0.0, es.eigenvalues().maxCoeff()));
}

}  // namespace vsgrasp
