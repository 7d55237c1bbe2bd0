// The online camera-arm calibration alone (grasp/blocks/camera_arm_calibration.h), on
// synthetic sessions drawn from its own noise model, and the mount geometry it corrects.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/grasp/blocks/camera_arm_calibration.h"

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;
const Eigen::Vector3d kCentre(-0.10, 0.55, 0.65);  // robot.yaml's pan axis

PanTiltGeometry mount() {
  PanTiltGeometry g;
  g.pan_axis_in_base = kCentre;
  g.tilt_height_m = 0.05;
  g.camera_in_tilt = {0.03, 0, 0.04};
  g.pan_min_rad = -1.57, g.pan_max_rad = 1.57, g.tilt_min_rad = -0.5, g.tilt_max_rad = 1.3;
  return g;
}

// The true error of a mount 40 mm and 2 deg off (directions from `seed`).
Eigen::Isometry3d trueError(std::uint64_t seed, double mm = 40, double deg = 2) {
  const PanTiltGeometry g = mount();
  return modelErrorTransform(g, withModelError(g, trialModelError(mm / 1000, seed), randomModelTurn(deg * kDeg, seed)));
}

// Runs drawn from the block's own model: stations over the table in front of the arm, the
// arm's error shared within a run with correlation rho, a tracker noise of 2 mm.
class SyntheticRobot {
 public:
  SyntheticRobot(std::uint64_t seed, double sigma = 0.0188, double rho = 0.6) : rng_(seed), sigma_(sigma), rho_(rho) {}
  void run(CameraArmCalibration& c, const Eigen::Isometry3d& C, int stations = 4, double outlier_m = 0) {
    std::normal_distribution<double> n(0, 1);
    std::uniform_real_distribution<double> u(0, 1);
    const Eigen::Vector3d shared = std::sqrt(rho_) * sigma_ * Eigen::Vector3d(n(rng_), n(rng_), n(rng_));
    const Eigen::Vector3d object(0.5 + 0.2 * u(rng_), -0.1 + 0.2 * u(rng_), 0.05);
    for (int s = 0; s < stations; ++s) {
      const Eigen::Vector3d own = std::sqrt(1 - rho_) * sigma_ * Eigen::Vector3d(n(rng_), n(rng_), n(rng_));
      const Eigen::Vector3d arm = object + Eigen::Vector3d(-0.12 + 0.04 * s, 0, 0.1 - 0.03 * s);
      const Eigen::Vector3d truth = arm + shared + own;
      for (int k = 0; k < 6; ++k) {
        CameraArmObservation o;
        o.station = station_, o.stamp_s = t_ += 0.033;
        o.arm = arm;
        o.seen = C * truth + 0.002 * Eigen::Vector3d(n(rng_), n(rng_), n(rng_));
        if (s == 1 && outlier_m > 0) o.seen.x() += outlier_m;
        o.seen_cov = Eigen::Matrix3d::Identity() * 4e-6;
        c.add(o);
      }
      ++station_;
    }
  }

 private:
  std::mt19937_64 rng_;
  double sigma_, rho_, t_ = 0;
  int station_ = 0;
};

Eigen::Matrix3d skewOf(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

double workspaceError_m(const CalibrationEstimate& e, const Eigen::Isometry3d& C) {
  return (e.transform() * e.workspace_m - C * e.workspace_m).norm();
}

double mahalanobis2(const CalibrationEstimate& e, const Eigen::Isometry3d& C) {
  const Eigen::AngleAxisd turn(C.linear());
  Eigen::Matrix<double, 6, 1> d;
  d << e.translation_m - (C * e.centre_m - e.centre_m), e.rotation_rad - turn.angle() * turn.axis();
  return d.dot(e.covariance.ldlt().solve(d));
}

}  // namespace

TEST(CameraArmCalibration, ConvergesAtTheWorkspaceAsTheArmNoiseAllows) {
  const Eigen::Isometry3d C = trueError(5);
  CameraArmCalibration cal(CalibrationParams{}, kCentre);
  SyntheticRobot robot(11);
  for (int r = 0; r < 30; ++r) robot.run(cal, C), cal.endRun();
  ASSERT_TRUE(cal.estimate());
  const CalibrationEstimate& e = *cal.estimate();
  EXPECT_EQ(e.runs, 30);
  EXPECT_EQ(e.stations, 120);
  // 30 runs of 4 stations at rho 0.5: ~sigma / sqrt(48) = 2.7 mm per axis at the workspace.
  EXPECT_LT(workspaceError_m(e, C), 0.010);
  EXPECT_LT(workspaceError_m(e, C), 3.5 * e.workspaceStd_m());
  EXPECT_LT(e.workspaceStd_m(), 0.006);
  EXPECT_TRUE(cal.trusted());
  EXPECT_TRUE(cal.correction().isApprox(e.transform()));
}

TEST(CameraArmCalibration, ItsCovarianceCoversTheTruth) {
  // 300 sessions of 3 runs. Where the grasps are, the data decide: the 3-D error of C there
  // lies inside the 95 % ellipsoid of its covariance (chi-square 3 dof: 7.81) about as often as
  // it should. The 6-D error (the turn is mostly the prior's) at least as often.
  int inside_ws = 0, inside_6d = 0, n = 300;
  for (int s = 0; s < n; ++s) {
    const Eigen::Isometry3d C = trueError(std::uint64_t(100 + s));
    CameraArmCalibration cal(CalibrationParams{}, kCentre);
    SyntheticRobot robot(std::uint64_t(5000 + s));
    for (int r = 0; r < 3; ++r) robot.run(cal, C), cal.endRun();
    const CalibrationEstimate& e = *cal.estimate();
    const Eigen::Matrix<double, 3, 6> J = (Eigen::Matrix<double, 3, 6>() << Eigen::Matrix3d::Identity(),
                                           -skewOf(e.transform().linear() * (e.workspace_m - e.centre_m)))
                                              .finished();
    const Eigen::Vector3d d = e.transform() * e.workspace_m - C * e.workspace_m;
    inside_ws += d.dot((J * e.covariance * J.transpose()).ldlt().solve(d)) <= 7.81;
    inside_6d += mahalanobis2(e, C) <= 12.59;
  }
  EXPECT_GE(inside_ws, int(0.90 * n));
  EXPECT_LE(inside_ws, int(0.99 * n));  // not so wide that it says nothing
  EXPECT_GE(inside_6d, int(0.90 * n));
}

TEST(CameraArmCalibration, AMistrackedStationDoesNotPullTheEstimate) {
  const Eigen::Isometry3d C = trueError(7);
  CameraArmCalibration clean(CalibrationParams{}, kCentre), dirty(CalibrationParams{}, kCentre);
  SyntheticRobot a(21), b(21);
  for (int r = 0; r < 8; ++r) {
    a.run(clean, C), clean.endRun();
    b.run(dirty, C, 4, r == 4 ? 0.30 : 0.0), dirty.endRun();  // one station 30 cm off: the object tracked, say
  }
  const double moved = (clean.estimate()->transform() * clean.estimate()->workspace_m -
                        dirty.estimate()->transform() * clean.estimate()->workspace_m)
                           .norm();
  EXPECT_LT(moved, 0.006);
  EXPECT_LT(workspaceError_m(*dirty.estimate(), C), 0.020);
}

TEST(CameraArmCalibration, ABumpedCameraIsDetectedAndTheEstimateReset) {
  const Eigen::Isometry3d C = trueError(9);
  CalibrationParams p;
  CameraArmCalibration cal(p, kCentre);
  SyntheticRobot robot(31);
  int false_alarms = 0;
  for (int r = 0; r < 20; ++r) robot.run(cal, C), false_alarms += cal.endRun().reset;
  EXPECT_LE(false_alarms, 1);
  Eigen::Isometry3d bumped = C;
  bumped.translation() += Eigen::Vector3d(0.05, -0.03, 0.04);  // 7 cm: well above the arm's noise
  robot.run(cal, bumped);
  CalibrationUpdate u = cal.endRun();
  if (!u.reset) robot.run(cal, bumped), u = cal.endRun();  // within two runs
  EXPECT_TRUE(u.reset) << u.message;
  EXPECT_NE(u.message.find("the camera moved"), std::string::npos);
  for (int r = 0; r < 6; ++r) robot.run(cal, bumped), cal.endRun();
  EXPECT_LT(workspaceError_m(*cal.estimate(), bumped), 0.015);
  EXPECT_LE(cal.estimate()->runs, 8);  // the runs before the bump are gone
}

TEST(CameraArmCalibration, TheArmNoiseGrowsToTheDataButNeverBelowItsSpecification) {
  // An arm worse than its specification (28 mm per axis against the configured 18.8): from 12
  // stations on the estimate's noise follows the residuals.
  const Eigen::Isometry3d C = trueError(12);
  CalibrationParams fixed;
  fixed.noise_min_stations = 0;
  CameraArmCalibration cal(CalibrationParams{}, kCentre), configured(fixed, kCentre);
  SyntheticRobot worse(61, 0.028), same(61, 0.028);  // the same stations for both
  worse.run(cal, C, 2), cal.endRun();
  same.run(configured, C, 2), configured.endRun();
  EXPECT_DOUBLE_EQ(cal.estimate()->arm_sigma_m, 0.0188);  // 2 stations: the configured figure
  for (int r = 0; r < 10; ++r) worse.run(cal, C), cal.endRun(), same.run(configured, C), configured.endRun();
  EXPECT_GT(cal.estimate()->arm_sigma_m, 0.022);
  EXPECT_LT(cal.estimate()->arm_sigma_m, 0.036);
  EXPECT_DOUBLE_EQ(configured.estimate()->arm_sigma_m, 0.0188);
  EXPECT_EQ(cal.estimate()->stations, 42);  // no grasp of the worse arm taken for a moved camera
  // A better arm (7.7 mm) keeps the specification.
  CameraArmCalibration better_cal(CalibrationParams{}, kCentre);
  SyntheticRobot better(62, 0.0077);
  for (int r = 0; r < 10; ++r) better.run(better_cal, C), better_cal.endRun();
  EXPECT_DOUBLE_EQ(better_cal.estimate()->arm_sigma_m, 0.0188);
}

TEST(CameraArmCalibration, NotTrustedUntilItsStdIsBelowTheBound) {
  const Eigen::Isometry3d C = trueError(3);
  CameraArmCalibration cal(CalibrationParams{}, kCentre);
  EXPECT_FALSE(cal.trusted());
  SyntheticRobot robot(41);
  robot.run(cal, C, 1), cal.endRun();  // one station: the arm's error is all there is
  ASSERT_TRUE(cal.estimate());
  EXPECT_GT(cal.estimate()->workspaceStd_m(), cal.params().trust_std_m);
  EXPECT_FALSE(cal.trusted());
  EXPECT_TRUE(cal.correction().isApprox(Eigen::Isometry3d::Identity()));
  // A run with no station (the gripper never seen at rest) changes nothing.
  const CalibrationUpdate none = cal.endRun();
  EXPECT_EQ(none.stations, 0);
  EXPECT_EQ(cal.estimate()->runs, 1);
}

TEST(CameraArmCalibration, FilesRoundTripAndBadOnesNameTheField) {
  const Eigen::Isometry3d C = trueError(4);
  CameraArmCalibration cal(CalibrationParams{}, kCentre);
  SyntheticRobot robot(51);
  for (int r = 0; r < 5; ++r) robot.run(cal, C), cal.endRun();
  const fs::path dir = fs::temp_directory_path() / ("vsgrasp_calib_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "calibration.yaml").string();
  saveCalibration(path, *cal.estimate());
  const CalibrationEstimate back = loadCalibration(path);
  EXPECT_TRUE(back.transform().isApprox(cal.estimate()->transform(), 1e-8));
  EXPECT_TRUE(back.covariance.isApprox(cal.estimate()->covariance, 1e-8));
  EXPECT_EQ(back.stations, cal.estimate()->stations);
  // Loaded, it is the prior: trusted at once, and what a controller without gripper observations uses.
  CameraArmCalibration nvgg(CalibrationParams{}, kCentre);
  nvgg.startFrom(back);
  EXPECT_EQ(nvgg.trusted(), cal.trusted());
  CameraArmCalibration elsewhere(CalibrationParams{}, kCentre + Eigen::Vector3d(0.1, 0, 0));
  EXPECT_THROW(elsewhere.startFrom(back), Error);

  const auto rewrite = [&](const std::string& from, const std::string& to) {
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    const std::string bad = (dir / "bad.yaml").string();
    std::ofstream(bad) << text;
    return bad;
  };
  const auto errorOf = [](const std::string& p) {
    try {
      loadCalibration(p);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(errorOf(rewrite("translation_m:", "translation:")).find("translation_m"), std::string::npos);
  EXPECT_NE(errorOf(rewrite("covariance: [", "covariance: [-1, ")).find("covariance"), std::string::npos);
  EXPECT_NE(errorOf((dir / "missing.yaml").string()).find("missing.yaml"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CameraArmCalibration, TheShippedParametersLoadAndBadOnesNameTheField) {
  const CalibrationParams p = loadCalibrationParams(VSGRASP_CONFIG_DIR);
  EXPECT_GT(p.arm_sigma_m, 0);
  const auto parse = [](const std::string& text) {
    return parseCalibrationParams(ConfigNode::parse(text, "calibration.yaml").child("online"));
  };
  const std::string ok =
      "online: {arm_sigma_m: 0.0188, run_correlation: 0.6, prior_translation_std_m: 0.1, prior_rotation_std_deg: 1.5, "
      "min_station_samples: 3, station_samples: 4, trust_std_m: 0.012, outlier_gate: 3, bump_gate_chi2: 16.27, "
      "bump_window_runs: 2, max_runs: 30, noise_min_stations: 12}";
  EXPECT_NO_THROW(parse(ok));
  try {
    parse(std::string(ok).replace(ok.find("station_samples: 4"), 18, "station_samples: 2"));
    ADD_FAILURE() << "station_samples below min_station_samples accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("station_samples"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse(std::string(ok).replace(ok.find("run_correlation: 0.6"), 20, "run_correlation: 1.5")), Error);
}

TEST(CameraMount, ACorrectedMountIsTheTruthAndPointsWhereItLooks) {
  const PanTiltGeometry truth = mount();
  const PanTiltGeometry model = withModelError(truth, {0.03, -0.02, 0.02}, {0.01, -0.02, 0.03});
  const PanTiltGeometry back = correctedMount(model, modelErrorTransform(truth, model));
  for (const auto& [pan, tilt] : {std::pair{-0.67, 0.68}, std::pair{0.3, 0.1}}) {
    const Eigen::Isometry3d a = cameraPoseInBase(truth, pan, tilt), b = cameraPoseInBase(back, pan, tilt);
    EXPECT_LT((a.translation() - b.translation()).norm(), 1e-12);
    EXPECT_LT((a.linear() - b.linear()).norm(), 1e-12);
  }
  // The turned mount still points its optical axis at the target.
  const Eigen::Vector3d target(0.6, 0.05, -0.05);
  const Eigen::Vector2d pt = panTiltLookingAt(model, target);
  const Eigen::Isometry3d T = cameraPoseInBase(model, pt.x(), pt.y());
  const Eigen::Vector3d in_cam = T.inverse() * target;
  EXPECT_LT(std::hypot(in_cam.x(), in_cam.y()) / in_cam.z(), 0.002);
}
