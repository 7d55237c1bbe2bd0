#include "vsgrasp/grasp/blocks/camera_arm_calibration.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <ctime>
#include <iomanip>
#include <sstream>

#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Jac = Eigen::Matrix<double, 3, 6>;

constexpr double kDeg = 3.14159265358979323846 / 180;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::Matrix3d rotationOf(const Eigen::Vector3d& rv) {
  const double a = rv.norm();
  return a > 0 ? Eigen::AngleAxisd(a, rv / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

Eigen::Vector3d rotationVectorOf(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// The Jacobian of C(a) = R (a - c) + c + t in (t, a left turn of R).
Jac jacobian(const Eigen::Matrix3d& R, const Eigen::Vector3d& a, const Eigen::Vector3d& c) {
  Jac J;
  J.leftCols<3>().setIdentity();
  J.rightCols<3>() = -skew(R * (a - c));
  return J;
}

double largestStd(const Eigen::Matrix3d& cov) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  return std::sqrt(std::max(0.0, es.eigenvalues().maxCoeff()));
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

}  // namespace

void CalibrationParams::validate() const {
  const auto fail = [](const std::string& f, const std::string& why) { throw Error("calibration: " + f + ": " + why); };
  if (!(arm_sigma_m > 0 && arm_sigma_m <= 1)) fail("arm_sigma_m", "must be in (0, 1] m");
  if (!(run_correlation >= 0 && run_correlation < 1)) fail("run_correlation", "must be in [0, 1)");
  if (!(prior_translation_std_m > 0 && prior_translation_std_m <= 10))
    fail("prior_translation_std_m", "must be in (0, 10] m");
  if (!(prior_rotation_std_deg > 0 && prior_rotation_std_deg <= 90))
    fail("prior_rotation_std_deg", "must be in (0, 90] deg");
  if (min_station_samples < 1) fail("min_station_samples", "must be >= 1");
  if (station_samples < min_station_samples) fail("station_samples", "must be >= min_station_samples");
  if (!(trust_std_m > 0)) fail("trust_std_m", "must be > 0 m");
  if (!(outlier_gate > 0)) fail("outlier_gate", "must be > 0");
  if (!(bump_gate_chi2 > 0)) fail("bump_gate_chi2", "must be > 0");
  if (bump_window_runs < 1) fail("bump_window_runs", "must be >= 1");
  if (max_runs < bump_window_runs) fail("max_runs", "must be >= bump_window_runs");
  if (noise_min_stations < 0) fail("noise_min_stations", "must be >= 0");
}

CalibrationParams parseCalibrationParams(const ConfigNode& s) {
  CalibrationParams p;
  p.arm_sigma_m = s.number("arm_sigma_m", 1e-4, 1.0);
  p.run_correlation = s.number("run_correlation", 0.0, 0.99);
  p.prior_translation_std_m = s.number("prior_translation_std_m", 1e-3, 10.0);
  p.prior_rotation_std_deg = s.number("prior_rotation_std_deg", 0.01, 90.0);
  p.min_station_samples = s.integer("min_station_samples", 1, 1000);
  p.station_samples = s.integer("station_samples", 1, 1000);
  p.trust_std_m = s.number("trust_std_m", 1e-4, 1.0);
  p.outlier_gate = s.number("outlier_gate", 0.5, 100.0);
  p.bump_gate_chi2 = s.number("bump_gate_chi2", 0.1, 1000.0);
  p.bump_window_runs = s.integer("bump_window_runs", 1, 100);
  p.max_runs = s.integer("max_runs", 1, 100000);
  p.noise_min_stations = s.integer("noise_min_stations", 0, 100000);
  s.rejectUnknownKeys();
  try {
    p.validate();
  } catch (const Error& e) {
    throw Error(s.file() + ": " + e.what());
  }
  return p;
}

CalibrationParams loadCalibrationParams(const std::string& config_dir) {
  const ConfigNode root = ConfigNode::loadFile(config_dir + "/calibration.yaml");
  return parseCalibrationParams(root.child("online"));
}

Eigen::Isometry3d CalibrationEstimate::transform() const {
  const Eigen::Matrix3d R = rotationOf(rotation_rad);
  Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
  C.linear() = R;
  C.translation() = centre_m + translation_m - R * centre_m;
  return C;
}

double CalibrationEstimate::translationStd_m() const { return largestStd(covariance.topLeftCorner<3, 3>()); }
double CalibrationEstimate::rotationStd_rad() const { return largestStd(covariance.bottomRightCorner<3, 3>()); }
double CalibrationEstimate::workspaceStd_m() const {
  const Jac J = jacobian(rotationOf(rotation_rad), workspace_m, centre_m);
  return largestStd(J * covariance * J.transpose());
}

CameraArmCalibration::CameraArmCalibration(CalibrationParams p, const Eigen::Vector3d& centre_m)
    : p_(std::move(p)), centre_(centre_m) {
  p_.validate();
  resetPrior();
}

void CameraArmCalibration::resetPrior() {
  prior_mean_.setZero();
  prior_cov_.setZero();
  prior_cov_.diagonal().head<3>().setConstant(std::pow(p_.prior_translation_std_m, 2));
  prior_cov_.diagonal().tail<3>().setConstant(std::pow(p_.prior_rotation_std_deg * kDeg, 2));
}

void CameraArmCalibration::startFrom(const CalibrationEstimate& e) {
  if ((e.centre_m - centre_).norm() > 1e-3)
    throw Error("calibration: its centre_m is not the robot model's pan-axis point (" + std::to_string(centre_.x()) +
                ", " + std::to_string(centre_.y()) + ", " + std::to_string(centre_.z()) + "): a file of another mount");
  prior_mean_ << e.translation_m, e.rotation_rad;
  prior_cov_ = e.covariance;
  runs_.clear();
  estimate_ = e;
  estimate_->runs = 0, estimate_->stations = 0, estimate_->samples = 0;
}

void CameraArmCalibration::add(const CameraArmObservation& o) {
  if (!station_.empty() && o.station != station_.back().station) closeStation();
  station_.push_back(o);
}

void CameraArmCalibration::closeStation() {
  const int n = int(station_.size());
  if (n >= p_.min_station_samples) {
    const int m = std::min(n, p_.station_samples);  // the last ones: the track has settled on the still arm
    Station s;
    double var = 0;
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> seen, arm;
      for (int i = n - m; i < n; ++i) seen.push_back(station_[i].seen[axis]), arm.push_back(station_[i].arm[axis]);
      s.seen[axis] = median(seen), s.arm[axis] = median(arm);
    }
    for (int i = n - m; i < n; ++i) var += station_[i].seen_cov.trace() / 3;
    s.seen_var_m2 = var / m;  // the samples of a track are correlated in time: no 1/m
    s.samples = m;
    running_.stations.push_back(s);
  }
  station_.clear();
}

// Covariance (per axis) between the stations of one run: the arm's error, correlated.
static Eigen::MatrixXd runCovariance(const std::vector<CameraArmCalibration::Station>& st, double sigma, double rho,
                                     const std::vector<double>& extra) {
  const int k = int(st.size());
  Eigen::MatrixXd S = Eigen::MatrixXd::Constant(k, k, rho * sigma * sigma);
  for (int i = 0; i < k; ++i) S(i, i) = sigma * sigma + st[i].seen_var_m2 + extra[i];
  return S;
}

std::optional<CalibrationEstimate> CameraArmCalibration::solve(const std::vector<Run>& runs, double sigma_m,
                                                               double* rss, int* used) const {
  const double s2 = sigma_m * sigma_m;
  std::vector<std::vector<double>> extra;  // Huber: extra variance of down-weighted stations
  int stations = 0, samples = 0;
  Eigen::Vector3d ws = Eigen::Vector3d::Zero();
  for (const Run& r : runs) {
    extra.emplace_back(r.stations.size(), 0.0);
    for (const Station& s : r.stations) ++stations, samples += s.samples, ws += s.arm;
  }
  if (stations == 0) return std::nullopt;
  Eigen::Vector3d t = prior_mean_.head<3>();
  Eigen::Matrix3d R = rotationOf(prior_mean_.tail<3>());
  const Mat6 prior_info = prior_cov_.inverse();
  Mat6 H;
  double wrss = 0;  // the weighted residuals' sum of squares, and the stations not ignored
  int kept = 0;
  for (int iter = 0; iter < 8; ++iter) {
    Vec6 x;
    x << t, rotationVectorOf(R);
    H = prior_info;
    wrss = 0, kept = 0;
    Vec6 g = prior_info * (prior_mean_ - x);
    for (std::size_t ri = 0; ri < runs.size(); ++ri) {
      const std::vector<Station>& st = runs[ri].stations;
      const int k = int(st.size());
      if (k == 0) continue;
      const Eigen::MatrixXd W = runCovariance(st, sigma_m, p_.run_correlation, extra[ri]).inverse();
      std::vector<Jac> J(k);
      std::vector<Eigen::Vector3d> res(k);
      for (int a = 0; a < k; ++a) {
        J[a] = jacobian(R, st[a].arm, centre_);
        res[a] = st[a].seen - (R * (st[a].arm - centre_) + centre_ + t);
        if (iter >= 2) {  // robust weights once near the solution: Huber, and none beyond twice the gate
          const double v = s2 + st[a].seen_var_m2, m = res[a].norm() / std::sqrt(v);
          const double w = m > p_.outlier_gate ? p_.outlier_gate / m : 1.0;
          extra[ri][std::size_t(a)] = m > 2 * p_.outlier_gate ? 1e6 * v : v * (1 / (w * w) - 1);
        }
      }
      for (int a = 0; a < k; ++a) {
        kept += extra[ri][std::size_t(a)] < 1e5 * s2;
        for (int b = 0; b < k; ++b) {
          H += W(a, b) * J[a].transpose() * J[b], g += W(a, b) * J[a].transpose() * res[b];
          wrss += W(a, b) * res[a].dot(res[b]);
        }
      }
    }
    const Vec6 d = H.ldlt().solve(g);
    t += d.head<3>();
    R = rotationOf(d.tail<3>()) * R;
    if (iter >= 3 && d.norm() < 1e-9) break;  // not before the robust weights have been applied
  }
  CalibrationEstimate e;
  e.centre_m = centre_;
  e.translation_m = t, e.rotation_rad = rotationVectorOf(R);
  e.covariance = H.inverse();
  e.workspace_m = ws / stations;
  e.stations = stations, e.samples = samples, e.runs = int(runs.size());
  e.stamp = utcNow();
  e.arm_sigma_m = sigma_m;
  if (rss) *rss = wrss;
  if (used) *used = kept;
  return e;
}

std::optional<CalibrationEstimate> CameraArmCalibration::estimateFrom(const std::vector<Run>& runs) const {
  double rss = 0;
  int used = 0;
  std::optional<CalibrationEstimate> e = solve(runs, p_.arm_sigma_m, &rss, &used);
  // With enough stations the arm's noise grows to the residuals' own (the reduced chi-square, at
  // most 4x): an arm worse than its specification. Never below it: the residuals show the scatter
  // within grasps, and the part of the error a grasp's stations share (what limits the estimate)
  // cannot be told from a few grasps; scaled down, the paper world's covariance covered the truth
  // in 2 of 7 sessions (docs/results/2026-12-calibration.md).
  if (e && p_.noise_min_stations > 0 && used >= p_.noise_min_stations && 3 * used > 6) {
    const double scale = std::clamp(std::sqrt(rss / (3.0 * used - 6)), 1.0, 4.0);
    e = solve(runs, p_.arm_sigma_m * scale);
  }
  return e;
}

// Chi-square of the median residual of `runs`' stations against `e` (3 dof).
double CameraArmCalibration::runChi2(const std::vector<const Run*>& runs, const CalibrationEstimate& e) const {
  const Eigen::Matrix3d R = rotationOf(e.rotation_rad);
  std::vector<Eigen::Vector3d> res;
  Jac Jm = Jac::Zero();
  double var_sum = 0;  // sum over all station pairs of their covariance (per axis)
  for (const Run* r : runs) {
    const std::vector<Station>& st = r->stations;
    var_sum += runCovariance(st, e.arm_sigma_m, p_.run_correlation, std::vector<double>(st.size(), 0.0)).sum();
    for (const Station& s : st) {
      res.push_back(s.seen - (R * (s.arm - centre_) + centre_ + e.translation_m));
      Jm += jacobian(R, s.arm, centre_);
    }
  }
  const int n = int(res.size());
  if (n == 0) return 0;
  Jm /= n;
  // The median residual (per axis), not the mean: one mistracked station is no bump; a moved
  // camera moves them all. Its variance: the mean's times 1.2 (a median of 4 normal samples).
  Eigen::Vector3d mean;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> v;
    for (const Eigen::Vector3d& r : res) v.push_back(r[axis]);
    std::sort(v.begin(), v.end());
    mean[axis] = n % 2 ? v[std::size_t(n / 2)] : (v[std::size_t(n / 2 - 1)] + v[std::size_t(n / 2)]) / 2;
  }
  const Eigen::Matrix3d V =
      Eigen::Matrix3d::Identity() * 1.2 * var_sum / (double(n) * n) + Jm * e.covariance * Jm.transpose();
  return mean.dot(V.ldlt().solve(mean));
}

CalibrationUpdate CameraArmCalibration::endRun() {
  closeStation();
  Run run = std::move(running_);
  running_ = Run();
  CalibrationUpdate u;
  u.stations = int(run.stations.size());
  if (run.stations.empty()) {
    u.message = "calibration: no station in this run (the gripper was not seen at rest)";
    return u;
  }
  if (estimate_) {
    u.chi2 = runChi2({&run}, *estimate_);
    std::vector<const Run*> window{&run};
    for (int i = int(runs_.size()) - 1; i >= 0 && int(window.size()) < p_.bump_window_runs; --i)
      window.push_back(&runs_[i]);
    if (window.size() > 1) u.chi2 = std::max(u.chi2, runChi2(window, *estimate_));
    if (u.chi2 > p_.bump_gate_chi2) {
      // The camera (or the arm) moved: the old runs are no longer of this robot.
      std::vector<Run> keep;
      for (auto it = window.rbegin(); it != window.rend(); ++it)
        if (*it != &run) keep.push_back(**it);
      runs_ = std::move(keep);
      resetPrior();  // a file's prior is of the camera before it moved
      u.reset = true;
    }
  }
  runs_.push_back(std::move(run));
  if (int(runs_.size()) > p_.max_runs) runs_.erase(runs_.begin(), runs_.end() - p_.max_runs);
  estimate_ = estimateFrom(runs_);
  std::ostringstream m;
  m << std::fixed << std::setprecision(1);
  if (u.reset)
    m << "calibration: the camera moved (chi-square " << u.chi2 << " > " << p_.bump_gate_chi2
      << " of the last runs' residuals): estimate reset to the last " << runs_.size() << " run(s); ";
  else
    m << "calibration: ";
  const CalibrationEstimate& e = *estimate_;
  m << "t (" << 1000 * e.translation_m.x() << ", " << 1000 * e.translation_m.y() << ", " << 1000 * e.translation_m.z()
    << ") mm, turn " << std::setprecision(2) << e.rotation_rad.norm() / kDeg << " deg, std at the workspace "
    << std::setprecision(1) << 1000 * e.workspaceStd_m() << " mm from " << e.stations << " stations of " << e.runs
    << " runs, arm noise " << 1000 * e.arm_sigma_m << " mm"
    << (trusted() ? ": used" : ": not used yet (std above trust_std_m)");
  u.message = m.str();
  return u;
}

bool CameraArmCalibration::trusted() const { return estimate_ && estimate_->workspaceStd_m() <= p_.trust_std_m; }

Eigen::Isometry3d CameraArmCalibration::correction() const {
  return trusted() ? estimate_->transform() : Eigen::Isometry3d::Identity();
}

void saveCalibration(const std::string& path, const CalibrationEstimate& e) {
  std::ostringstream s;
  s << std::setprecision(10);
  const auto vec = [&](const Eigen::Vector3d& v) { s << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]"; };
  s << "# vsgrasp camera-arm calibration (CameraArmCalibration, grasp/blocks/camera_arm_calibration.h).\n"
       "# C(p) = R (p - centre) + centre + t maps where a point is (base frame) to where the camera sees it\n"
       "# through robot.yaml's mount; the controller takes C out of its model (correctedMount).\n";
  s << "stamp: \"" << e.stamp << "\"  # UTC, when it was estimated\n";
  s << "runs: " << e.runs << "  # grasps it was estimated from (0: as loaded from another file)\n";
  s << "stations: " << e.stations << "  # arm stations (the gripper seen at rest after one command)\n";
  s << "samples: " << e.samples << "  # gripper observations in them\n";
  s << "centre_m: ", vec(e.centre_m), s << "  # m, the rotation centre: robot.yaml's pan-axis point\n";
  s << "translation_m: ", vec(e.translation_m), s << "  # m, t\n";
  s << "rotation_rad: ", vec(e.rotation_rad), s << "  # rad, rotation vector of R\n";
  s << "workspace_m: ", vec(e.workspace_m), s << "  # m, mean arm position of the stations\n";
  s << "arm_sigma_m: " << e.arm_sigma_m << "  # m, per-axis std of the arm's error it was estimated with\n";
  s << "covariance: [";
  for (int i = 0; i < 36; ++i) s << (i ? ", " : "") << e.covariance(i / 6, i % 6);
  s << "]  # of (t_x, t_y, t_z, r_x, r_y, r_z), m^2, m rad, rad^2; row-major 6x6\n";
  writeFileAtomically(path, s.str());
}

CalibrationEstimate loadCalibration(const std::string& path) {
  const ConfigNode n = ConfigNode::loadFile(path);
  const auto vec = [&](const std::string& key, double lim) {
    const auto v = n.numbers(key, 3, 3, -lim, lim);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  };
  CalibrationEstimate e;
  e.stamp = n.text("stamp");
  e.runs = n.integer("runs", 0, 1000000);
  e.stations = n.integer("stations", 0, 100000000);
  e.samples = n.integer("samples", 0, 2000000000);
  e.centre_m = vec("centre_m", 100);
  e.translation_m = vec("translation_m", 10);
  e.rotation_rad = vec("rotation_rad", 3.2);
  e.workspace_m = vec("workspace_m", 100);
  e.arm_sigma_m = n.number("arm_sigma_m", 1e-5, 1.0);
  const auto c = n.numbers("covariance", 36, 36, -100, 100);
  for (int i = 0; i < 36; ++i) e.covariance(i / 6, i % 6) = c[std::size_t(i)];
  n.rejectUnknownKeys();
  const Mat6 sym = (e.covariance + e.covariance.transpose()) / 2;
  if ((e.covariance - sym).cwiseAbs().maxCoeff() > 1e-12 * (1 + sym.cwiseAbs().maxCoeff()) ||
      sym.llt().info() != Eigen::Success)
    throw Error(n.path("covariance") + ": not a symmetric positive definite 6x6 matrix");
  e.covariance = sym;
  return e;
}

}  // namespace vsgrasp
