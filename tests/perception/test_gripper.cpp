// Finger-space filter, gripper detection and the gripper Kalman filter on
// ray-cast scenes with the fingers at known poses.
#include <gtest/gtest.h>
#include <pcl/common/point_tests.h>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/perception/gripper_tracker.h"

using namespace vsgrasp;
using vsgrasp::test::sideGrasp;

namespace {

GripperGeometry geometry() {
  GripperGeometry g;
  g.width_m = 0.13, g.finger_width_m = 0.02, g.finger_thickness_m = 0.015, g.finger_length_m = 0.06;
  g.max_opening_m = 0.11, g.max_error_m = 0.04;
  return g;
}

struct Scene {
  SyntheticScene scene;
  Eigen::Isometry3d T_base_camera = lookAt({-0.07, 0, 0.74}, {0.55, 0, -0.05});
  void addFinger(const Eigen::Isometry3d& T_base_gripper, int finger, double opening = 0.11) {
    const GripperGeometry g = geometry();
    const double s = finger == 1 ? -1 : 1, gw = opening + g.finger_width_m;
    SceneBox b;
    b.pose = T_base_gripper * Eigen::Translation3d(s * gw / 2, 0, -g.finger_length_m / 2);
    b.half_extents = {g.finger_width_m / 2, g.finger_thickness_m / 2, g.finger_length_m / 2};
    b.material.bgr = {10, 10, 10};
    scene.boxes.push_back(b);
  }
  Scene() {
    ScenePlane table{{0, 0, -0.05}, {0, 0, 1}, {}};
    table.material.bgr = {120, 150, 180};
    scene.planes.push_back(table);
  }
  pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr cloud(PinholeIntrinsics& k) const {
    k = defaultSyntheticIntrinsics();
    return frameToCloud(scene.render(k, T_base_camera));
  }
};

GripperTrackerParams params() { return GripperTrackerParams{}; }

}  // namespace

TEST(FingerSpace, MatchesThePaperEquation) {
  FingerGeometry g;  // g_w 0.13, f_w 0.02, f_t 0.015, f_l 0.06, eps 0.04
  const FingerSpace e1 = fingerSpace(g, 1), e2 = fingerSpace(g, 2);
  EXPECT_NEAR(e1.min.x(), (-0.13 - 0.02) / 2 - 0.04, 1e-12);
  EXPECT_NEAR(e1.max.x(), (-0.13 + 0.02) / 2 + 0.04, 1e-12);
  EXPECT_NEAR(e2.min.x(), (0.13 - 0.02) / 2 - 0.04, 1e-12);
  EXPECT_NEAR(e2.max.x(), (0.13 + 0.02) / 2 + 0.04, 1e-12);
  EXPECT_NEAR(e1.min.y(), -0.0075 - 0.04, 1e-12);
  EXPECT_NEAR(e1.max.y(), 0.0075 + 0.04, 1e-12);
  EXPECT_NEAR(e1.min.z(), -0.06 - 0.04, 1e-12);
  EXPECT_NEAR(e1.max.z(), 0.04, 1e-12);
  EXPECT_ERROR_MENTIONS(fingerSpace(g, 3), "finger must be 1 or 2");
  g.finger_length_m = 0;
  EXPECT_ERROR_MENTIONS(fingerSpace(g, 1), "finger length");
}

TEST(GripperDetector, BothFingersAtTheirTruePoseEvenWhenTheModelIsThreeCentimetresOff) {
  Scene s;
  const Eigen::Isometry3d truth = sideGrasp({0.42, -0.05, 0.12});
  s.addFinger(truth, 1);
  s.addFinger(truth, 2);
  // A black distractor outside both finger spaces.
  SceneBox distractor;
  distractor.pose = Eigen::Translation3d(0.42, 0.20, 0.0) * Eigen::Isometry3d::Identity();
  distractor.half_extents = {0.02, 0.02, 0.04};
  distractor.material.bgr = {5, 5, 5};
  s.scene.boxes.push_back(distractor);
  PinholeIntrinsics k;
  const auto cloud = s.cloud(k);
  GripperDetector detector(params(), geometry());
  const Eigen::Vector3d centre_true = s.T_base_camera.inverse() * (truth * graspCentreInGripper(geometry()));
  for (const Eigen::Vector3d& model_error : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.02, -0.02, 0.01)}) {
    Eigen::Isometry3d nominal = truth;
    nominal.translation() += model_error;
    GripperDebug debug;
    const GripperObservation o = detector.detect(cloud, k, s.T_base_camera.inverse() * nominal, 0.11, &debug);
    ASSERT_TRUE(o.fingers[0].detected && o.fingers[1].detected) << o.failure;
    ASSERT_TRUE(o.gripper_in_camera.has_value()) << o.failure;
    EXPECT_LT((*o.gripper_in_camera - centre_true).norm(), 0.012) << "model error " << model_error.transpose();
    // The debug images: each test keeps a subset of the previous one.
    for (const FingerSpaceDebug& d : debug.fingers) {
      EXPECT_GE(cv::countNonZero(d.in_projection), cv::countNonZero(d.colour_match));
      EXPECT_GE(cv::countNonZero(d.colour_match), cv::countNonZero(d.filtered));
      EXPECT_GT(cv::countNonZero(d.filtered), 25);
      EXPECT_FALSE(d.rectangle.empty());
    }
  }
}

TEST(VisibleBoxCentroid, FacesTowardsTheCameraPullTheMeanByTheirProjectedArea) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d h(0.01, 0.0075, 0.03);
  // Seen straight along a face normal only that face is seen: the mean is on it.
  EXPECT_TRUE(visibleBoxCentroidOffset(I, h, Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(0.01, 0, 0)));
  EXPECT_TRUE(visibleBoxCentroidOffset(I, h, -Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d(0, -0.0075, 0)));
  // A cube seen along its diagonal: three equal faces, the mean h/3 along each axis.
  const Eigen::Vector3d cube(0.01, 0.01, 0.01), diagonal = Eigen::Vector3d(1, -1, 1).normalized();
  EXPECT_TRUE(visibleBoxCentroidOffset(I, cube, diagonal).isApprox(Eigen::Vector3d(1, -1, 1) * 0.01 / 3));
  // Rotating the box and the view together rotates the offset.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d v = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  EXPECT_TRUE(visibleBoxCentroidOffset(R, h, R * v).isApprox(R * visibleBoxCentroidOffset(I, h, v)));
}

TEST(GripperDetector, EachFingerCentreIsFoundAcrossTheFingerFromWhereverTheCameraLooks) {
  // Cameras beside and above the fingers (as the simulated mast, 55 cm to the left) see
  // the faces towards them; the mean of those points alone is ~5 mm off the centre.
  const Eigen::Isometry3d truth = sideGrasp({0.45, 0.0, 0.10});
  const GripperGeometry g = geometry();
  for (const Eigen::Vector3d& eye :
       {Eigen::Vector3d(-0.10, 0.55, 0.75), Eigen::Vector3d(-0.07, 0, 0.74), Eigen::Vector3d(0.0, -0.50, 0.50)}) {
    Scene s;
    s.T_base_camera = lookAt(eye, {0.45, 0.0, 0.08});
    s.addFinger(truth, 1);
    s.addFinger(truth, 2);
    PinholeIntrinsics k;
    GripperDetector detector(params(), g);
    const Eigen::Isometry3d T_cg = s.T_base_camera.inverse() * truth;
    const GripperObservation o = detector.detect(s.cloud(k), k, T_cg, 0.11);
    ASSERT_TRUE(o.gripper_in_camera.has_value()) << o.failure << " camera at " << eye.transpose();
    for (int i = 0; i < 2; ++i) {
      const double sx = i == 0 ? -1 : 1;
      const Eigen::Vector3d centre =
          truth * Eigen::Vector3d(sx * (0.11 + g.finger_width_m) / 2, 0, -g.finger_length_m / 2);
      const Eigen::Vector3d found = truth.inverse() * (s.T_base_camera * o.fingers[i].position_in_camera);
      const Eigen::Vector3d want = truth.inverse() * centre;
      // Across the finger (x_G, y_G): within 1.5 mm; along it the tips decide (within 2 mm).
      EXPECT_LT((found - want).head<2>().norm(), 0.0015) << "finger " << i + 1 << ", camera at " << eye.transpose()
                                                         << ": off by " << 1000 * (found - want).transpose() << " mm";
      EXPECT_LT(std::abs(found.z() - want.z()), 0.002) << "finger " << i + 1 << ", camera at " << eye.transpose()
                                                       << ": along by " << 1000 * (found.z() - want.z()) << " mm";
    }
    // The paper's finger position (the plain mean of the seen points, the paper profile's
    // track.finger_position: pixel_mean) sits across the finger towards the camera.
    GripperTrackerParams plain = params();
    plain.correct_seen_faces = false;
    const GripperObservation m = GripperDetector(plain, g).detect(s.cloud(k), k, T_cg, 0.11);
    for (int i = 0; i < 2; ++i) {
      ASSERT_TRUE(m.fingers[i].detected);
      const Eigen::Vector3d corrected = truth.inverse() * (s.T_base_camera * o.fingers[i].position_in_camera);
      const Eigen::Vector3d mean = truth.inverse() * (s.T_base_camera * m.fingers[i].position_in_camera);
      const Eigen::Vector3d to_eye = truth.inverse() * eye - mean;
      const Eigen::Vector2d shift = (mean - corrected).head<2>();
      EXPECT_GT(shift.norm(), 0.002) << "finger " << i + 1 << ", camera at " << eye.transpose();
      EXPECT_GT(shift.dot(to_eye.head<2>().normalized()), 0.0)
          << "finger " << i + 1 << ", camera at " << eye.transpose();
    }
  }
}

TEST(GripperDetector, OneFingerGivesTheGripperThroughBetaAndNoneIsAFailure) {
  const Eigen::Isometry3d truth = sideGrasp({0.45, 0.03, 0.10});
  GripperDetector detector(params(), geometry());
  const Eigen::Vector3d centre_base = truth * graspCentreInGripper(geometry());
  for (int only : {1, 2}) {
    Scene s;
    s.addFinger(truth, only);
    PinholeIntrinsics k;
    const GripperObservation o = detector.detect(s.cloud(k), k, s.T_base_camera.inverse() * truth, 0.11);
    EXPECT_EQ(o.fingers[only - 1].detected, true);
    EXPECT_EQ(o.fingers[2 - only].detected, false);
    ASSERT_TRUE(o.gripper_in_camera.has_value());
    EXPECT_LT((s.T_base_camera * *o.gripper_in_camera - centre_base).norm(), 0.015) << "finger " << only;
  }
  // No fingers, only a black box beside the gripper: nothing is detected.
  Scene s;
  SceneBox distractor;
  distractor.pose = truth * Eigen::Translation3d(0.0, 0.0, -0.25);  // 25 cm beyond the fingertips
  distractor.half_extents = {0.02, 0.02, 0.02};
  distractor.material.bgr = {5, 5, 5};
  s.scene.boxes.push_back(distractor);
  PinholeIntrinsics k;
  const GripperObservation o = detector.detect(s.cloud(k), k, s.T_base_camera.inverse() * truth, 0.11);
  EXPECT_FALSE(o.gripper_in_camera.has_value());
  EXPECT_NE(o.failure.find("no finger"), std::string::npos) << o.failure;
}

TEST(GripperDetector, AWiderSearchMarginFindsFingersBeyondEpsilonButNeedsBoth) {
  // The model is 6 cm off vertically (more than epsilon = 4 cm): the paper's spaces miss the fingers.
  const Eigen::Isometry3d truth = sideGrasp({0.45, 0.0, 0.12});
  Eigen::Isometry3d nominal = truth;
  nominal.translation() += Eigen::Vector3d(0.0, 0.0, 0.06);
  GripperDetector detector(params(), geometry());
  const Eigen::Vector3d centre_base = truth * graspCentreInGripper(geometry());
  Scene both;
  both.addFinger(truth, 1);
  both.addFinger(truth, 2);
  PinholeIntrinsics k;
  const auto cloud = both.cloud(k);
  const Eigen::Isometry3d T_cn = both.T_base_camera.inverse() * nominal;
  EXPECT_FALSE(detector.detect(cloud, k, T_cn, 0.11).gripper_in_camera.has_value());
  // The search margin grows with the time unseen, from epsilon to the cap.
  const GripperTrackerParams p = params();
  EXPECT_DOUBLE_EQ(detector.searchMargin(-1), 0.04);
  EXPECT_DOUBLE_EQ(detector.searchMargin(0), 0.04);
  EXPECT_NEAR(detector.searchMargin(0.5), 0.04 + 0.5 * p.search_growth_m_s, 1e-12);
  EXPECT_DOUBLE_EQ(detector.searchMargin(100), p.max_search_margin_m);
  const GripperObservation o = detector.detect(cloud, k, T_cn, 0.11, nullptr, p.max_search_margin_m);
  ASSERT_TRUE(o.gripper_in_camera.has_value()) << o.failure;
  EXPECT_LT((both.T_base_camera * *o.gripper_in_camera - centre_base).norm(), 0.015);
  // While searching one finger is not enough: a wide space may hold the other finger.
  Scene one;
  one.addFinger(truth, 2);
  const GripperObservation o1 = detector.detect(one.cloud(k), k, T_cn, 0.11, nullptr, p.max_search_margin_m);
  EXPECT_FALSE(o1.gripper_in_camera.has_value());
  EXPECT_NE(o1.failure.find("one finger only"), std::string::npos) << o1.failure;
  // Off by 6 cm across the opening, both wide spaces hold the same finger: a failure, not a
  // wrong estimate (the distance check).
  Eigen::Isometry3d across = truth;
  across.translation() += truth.linear().col(0) * 0.06;
  const GripperObservation o2 =
      detector.detect(cloud, k, both.T_base_camera.inverse() * across, 0.11, nullptr, p.max_search_margin_m);
  EXPECT_FALSE(o2.gripper_in_camera.has_value());
  EXPECT_NE(o2.failure.find("finger distance"), std::string::npos) << o2.failure;
}

TEST(GripperDetector, FingersAtTheWrongDistanceAreAFailure) {
  Scene s;
  const Eigen::Isometry3d truth = sideGrasp({0.42, 0.0, 0.12});
  s.addFinger(truth, 1, 0.11);
  s.addFinger(truth, 2, 0.11);
  PinholeIntrinsics k;
  GripperDetector detector(params(), geometry());
  // The controller believes the gripper is nearly closed (g_w = 0.05 m): the fingers seen 13 cm apart do not fit.
  const GripperObservation o = detector.detect(s.cloud(k), k, s.T_base_camera.inverse() * truth, 0.03);
  EXPECT_FALSE(o.gripper_in_camera.has_value());
  EXPECT_NE(o.failure.find("finger distance"), std::string::npos) << o.failure;
}

TEST(FingerSpaceFilter, BehavesLikeAPclFilter) {
  Scene s;
  const Eigen::Isometry3d truth = sideGrasp({0.42, 0.0, 0.12});
  s.addFinger(truth, 2);
  PinholeIntrinsics k;
  const auto cloud = s.cloud(k);
  FingerSpaceFilter<pcl::PointXYZRGBA> f;
  f.setInputCloud(cloud);
  f.setIntrinsics(k);
  f.setGripperPose(s.T_base_camera.inverse() * truth);
  f.setSpace(FingerGeometry{}, 2);
  pcl::Indices kept, rest;
  f.filter(kept);
  f.setNegative(true);
  f.filter(rest);
  EXPECT_GT(kept.size(), 25u);
  std::size_t finite = 0;
  for (const auto& p : *cloud) finite += pcl::isFinite(p);
  EXPECT_EQ(kept.size() + rest.size(), finite);  // points without depth are in neither
  // Every kept point is dark and inside E_2.
  const Eigen::Isometry3d T_gc = (s.T_base_camera.inverse() * truth).inverse();
  for (const auto i : kept) {
    EXPECT_LE(std::max({(*cloud)[i].r, (*cloud)[i].g, (*cloud)[i].b}), 60);
    EXPECT_TRUE(f.getSpace().contains(T_gc * (*cloud)[i].getVector3fMap().cast<double>()));
  }
  EXPECT_ERROR_MENTIONS(f.setMaxIntensity(300), "max intensity");
  PinholeIntrinsics wrong = k;
  wrong.width = 320;
  f.setIntrinsics(wrong);
  f.setNegative(false);
  EXPECT_ERROR_MENTIONS(f.filter(kept), "do not match the cloud");
}

TEST(GripperKalman, MissingDetectionsInflateTheUncertaintyAndMeasurementsShrinkIt) {
  GripperTrackerParams p;
  PointKalmanFilter kf(p);
  const Eigen::Vector3d truth(0.4, 0.1, 0.2);
  kf.reset(truth + Eigen::Vector3d(0.03, 0, 0), 0.0);  // the controller's estimate, 3 cm off
  const double start = kf.uncertainty_m();
  double t = 0;
  for (int i = 0; i < 30; ++i) {
    kf.predict(t += 1.0 / 30);
    kf.update(truth);
  }
  EXPECT_LT((kf.position() - truth).norm(), 0.003);
  const double settled = kf.uncertainty_m();
  EXPECT_LT(settled, start / 3);
  double previous = settled;
  for (int i = 0; i < 10; ++i) {
    kf.predict(t += 1.0 / 30);
    kf.failure();
    EXPECT_GT(kf.uncertainty_m(), previous);
    previous = kf.uncertainty_m();
  }
  EXPECT_GT(previous, 10 * settled);
  kf.predict(t += 1.0 / 30);
  kf.update(truth);
  EXPECT_LT(kf.uncertainty_m(), previous / 2);
  PointKalmanFilter fresh(p);
  EXPECT_ERROR_MENTIONS(fresh.update(truth), "before reset");
}
