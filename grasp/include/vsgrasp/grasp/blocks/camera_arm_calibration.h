#pragma once
// Online camera-arm calibration (beyond the paper): the systematic error between the
// controller's camera model and the arm, estimated from the gripper observations a
// visual servo already makes, without a calibration target.
//
// What is estimated: a rigid transform C of the base frame, C(p) = R (p - c) + c + t,
// that maps where the gripper really is to where the camera sees it through the
// nominal model (the mount of robot.yaml: modelErrorTransform in camera_mount.h).
// c is the nominal mount's pan-axis point, so (t, R) are the translation and the
// turn of the camera mount. The controller's model uses C^-1 (correctedMount).
//
// From what: each observation pairs the gripper's grasp centre seen through the nominal
// model with the arm's own estimate of it (joint readings, nominal kinematics) at the
// frame's exposure: seen = C(arm + e), e the arm's non-repeatable error. Samples taken
// while the arm rests after one command form a station (their median is one
// measurement: they share e); the stations of one run (a grasp) share much of e too
// (run_correlation), so each run's stations are weighted as one correlated block.
//
// Observability: t from any station. R only through the spread of the stations: a turn
// theta moves a point by theta x (p - c), and over a workspace of extent L seen from
// ~1 m it differs from a translation by only theta L. So R is weakly observable from the
// poses one grasp visits; a Gaussian prior (prior_rotation_std_deg) keeps it sane, and
// the covariance says how well it is known. What the grasp needs, C at the workspace,
// is well observed: workspaceStd_m.
//
// Trust: the estimate corrects the model only once its workspace std is below
// trust_std_m. Bumps: each run's mean residual against the estimate before it is tested
// (chi-square, also over the last bump_window_runs runs); one that contradicts it resets
// the estimate to the runs of the window.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace vsgrasp {

class ConfigNode;

struct CameraArmObservation {
  double stamp_s = 0;
  int station = 0;  // which arm command of the run: its samples share the arm's error
  // The grasp centre as the camera sees it through the nominal model (base frame, m), its
  // covariance (the tracker's, m^2), and where the arm's own pose puts it at the exposure.
  Eigen::Vector3d seen = Eigen::Vector3d::Zero();
  Eigen::Matrix3d seen_cov = Eigen::Matrix3d::Zero();
  Eigen::Vector3d arm = Eigen::Vector3d::Zero();
};

struct CalibrationParams {
  double arm_sigma_m = 0.0188;   // per-axis std of the arm's non-repeatable error
  double run_correlation = 0.6;  // correlation of that error between two stations of one run
  double prior_translation_std_m = 0.10;
  double prior_rotation_std_deg = 1.5;
  int min_station_samples = 3;  // a station counts with at least this many samples
  int station_samples = 4;      // ... its last this many are its median
  double trust_std_m = 0.012;   // used once workspaceStd_m is below this
  double outlier_gate =
      3.0;  // a station's standardised residual above this is down-weighted (Huber), above twice it ignored
  double bump_gate_chi2 = 16.27;  // chi-square (3 dof) of a run's median residual: p = 0.001
  int bump_window_runs = 2;       // also tested over this many last runs together; a reset keeps them
  int max_runs = 30;              // the oldest runs are dropped beyond this
  // From this many stations on, the arm's noise grows to the residuals' own scatter when that is
  // larger (the reduced chi-square, at most 4 x arm_sigma_m); 0 = always arm_sigma_m.
  int noise_min_stations = 12;
  void validate() const;  // throws vsgrasp::Error naming the field
};
// configs/calibration.yaml's `online` section.
CalibrationParams parseCalibrationParams(const ConfigNode& section);
CalibrationParams loadCalibrationParams(const std::string& config_dir);

struct CalibrationEstimate {
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  // c: the nominal mount's pan-axis point
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();                        // rotation vector of R
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // (t, rotation), m and rad
  Eigen::Vector3d workspace_m = Eigen::Vector3d::Zero();                         // mean arm position of the stations
  int stations = 0, runs = 0, samples = 0;
  std::string stamp;       // UTC, ISO 8601: when it was estimated
  double arm_sigma_m = 0;  // per-axis std of the arm's error it was estimated with (configured, or the data's)
  Eigen::Isometry3d transform() const;  // C
  double translationStd_m() const;      // largest std of t (sqrt of the largest eigenvalue)
  double rotationStd_rad() const;       // ... of the rotation
  double workspaceStd_m() const;        // ... of C(workspace_m): what a grasp there needs
};

// Calibration files (YAML, like a camera_info file): the estimate with its time, counts and
// covariance. Load throws vsgrasp::Error naming the file and field.
void saveCalibration(const std::string& path, const CalibrationEstimate& e);
CalibrationEstimate loadCalibration(const std::string& path);

// What endRun did, for the caller's log.
struct CalibrationUpdate {
  int stations = 0;     // of the run just ended
  bool reset = false;   // a bump was detected: the estimate restarted from the window's runs
  double chi2 = 0;      // the run's (or window's, if larger) test statistic; 0 with no estimate before
  std::string message;  // one line: what was estimated, or why it was reset
};

class CameraArmCalibration {
 public:
  // `centre_m`: the nominal mount's pan-axis point (the rotation centre).
  CameraArmCalibration(CalibrationParams p, const Eigen::Vector3d& centre_m);
  // Starts from a saved estimate: it becomes the prior (mean and covariance).
  void startFrom(const CalibrationEstimate& e);
  // A sample of the running run; samples of one station must come together.
  void add(const CameraArmObservation& o);
  // Ends the running run: its stations are tested against the estimate, then added to it.
  CalibrationUpdate endRun();
  const std::optional<CalibrationEstimate>& estimate() const { return estimate_; }
  bool trusted() const;
  // What the controller's model should take out: the estimate once trusted, else identity.
  Eigen::Isometry3d correction() const;
  const CalibrationParams& params() const { return p_; }

  struct Station {
    Eigen::Vector3d seen, arm;
    double seen_var_m2 = 0;  // the median's variance per axis (tracker)
    int samples = 0;
  };

 private:
  struct Run {
    std::vector<Station> stations;
  };
  void closeStation();
  void resetPrior();  // the configured prior: zero mean, prior_*_std
  // MAP of `runs` with the arm noise `sigma_m`; also the weighted residuals' sum of squares and
  // the stations not ignored as outliers.
  std::optional<CalibrationEstimate> solve(const std::vector<Run>& runs, double sigma_m, double* rss = nullptr,
                                           int* used = nullptr) const;
  std::optional<CalibrationEstimate> estimateFrom(const std::vector<Run>& runs) const;  // noise scaled to the data
  double runChi2(const std::vector<const Run*>& runs, const CalibrationEstimate& e) const;
  CalibrationParams p_;
  Eigen::Vector3d centre_;
  Eigen::Matrix<double, 6, 1> prior_mean_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> prior_cov_;
  std::vector<CameraArmObservation> station_;  // the station being collected
  Run running_;
  std::vector<Run> runs_;
  std::optional<CalibrationEstimate> estimate_;
};

}  // namespace vsgrasp
