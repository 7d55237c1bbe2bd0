#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <random>
#include <sstream>

#include "../../test_util.h"
#include "box_scene.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/drivers/arm_kinematics.h"
#include "vsgrasp/experiments/sim_referee.h"
#include "vsgrasp/sim/depth_sensor_model.h"
#include "vsgrasp/sim/mujoco_world.h"
#include "vsgrasp/sim/scene_models.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_assets.h"
#include "vsgrasp/sim/sim_cell.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

namespace {

double stddev(const cv::Mat& depth, double mean_of) {
  double s = 0;
  int n = 0;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u)
      if (std::isfinite(depth.at<float>(v, u))) s += std::pow(depth.at<float>(v, u) - mean_of, 2), ++n;
  return std::sqrt(s / n);
}

SimCell makeCell(std::uint64_t seed) {
  return SimCell(loadSimConfig(kConfigs), loadObjectCatalog(kConfigs + "/objects.yaml"), seed);
}
}  // namespace

TEST(DepthSensor, NoiseFollowsTheZSquaredLawOnAFlatWall) {
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  DepthSensorParams p;
  p.shadows = false;
  std::mt19937_64 rng(3);
  for (double z : {1.0, 2.0}) {
    cv::Mat wall(k.height, k.width, CV_32FC1, cv::Scalar(z));
    applyDepthSensorModel(wall, k, p, rng);
    const double law = p.noise_coeff * z * z;
    EXPECT_NEAR(stddev(wall, z), law, 0.2 * law) << "at " << z << " m";
  }
}

TEST(DepthSensor, RangeAndQuantisation) {
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  DepthSensorParams p;
  p.noise_coeff = 0;
  p.shadows = false;
  std::mt19937_64 rng(1);
  cv::Mat d(1, 5, CV_32FC1);
  d.at<float>(0, 0) = 0.3f, d.at<float>(0, 1) = 4.0f, d.at<float>(0, 2) = 1.0f, d.at<float>(0, 3) = 2.0f;
  d.at<float>(0, 4) = 2.0043f;
  applyDepthSensorModel(d, k, p, rng);
  EXPECT_TRUE(std::isnan(d.at<float>(0, 0)));
  EXPECT_TRUE(std::isnan(d.at<float>(0, 1)));
  // Quantised through disparity: depth steps of z^2 / (f b subpixel), 3 mm at 1 m, 13 mm at 2 m.
  const double fb = k.fx * p.baseline_m, step2 = 4.0 / (fb * p.subpixel);
  EXPECT_NEAR(d.at<float>(0, 2), 1.0, 0.0016);
  EXPECT_NEAR(d.at<float>(0, 3), 2.0, step2 / 2 + 1e-6);
  for (int u = 2; u < 5; ++u) {  // every output lies on the disparity grid
    const double steps = fb / d.at<float>(0, u) * p.subpixel;
    EXPECT_NEAR(steps, std::round(steps), 1e-3);
  }
}

TEST(DepthSensor, ProjectorShadowFallsBesideOccludingEdges) {
  const SyntheticScene s = test::boxBeforeWall();
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  RgbdFrame f = s.render(k, test::boxCamera());
  DepthSensorParams p;
  p.noise_coeff = 0;
  p.quantise = false;
  std::mt19937_64 rng(1);
  cv::Mat d = f.depth.clone();
  applyDepthSensorModel(d, k, p, rng);
  // Row through the box: right of its right edge (projector on the left), a
  // band of width f b (1/z_near - 1/z_far) loses its depth.
  const int v = 240;
  int edge = -1;
  for (int u = 320; u < 639; ++u)
    if (f.depth.at<float>(v, u) < 1.5f && f.depth.at<float>(v, u + 1) > 1.5f) edge = u;
  ASSERT_GT(edge, 0);
  const double band = k.fx * p.baseline_m * (1 / 0.95 - 1 / 2.0);
  int missing = 0;
  for (int u = edge + 1; u < 639 && std::isnan(d.at<float>(v, u)); ++u) ++missing;
  EXPECT_NEAR(missing, band, 2.0);
  EXPECT_TRUE(std::isfinite(d.at<float>(v, edge)));  // the occluder itself keeps its depth
}

TEST(Sim, DepthBeforeNoiseMatchesTheTableWithinAMillimetre) {
  SimCell cell = makeCell(1);
  cell.placeObject("water_bottle");
  const RgbdFrame f = cell.grab(false);
  const PinholeIntrinsics& k = f.intrinsics;
  int checked = 0;
  for (int u : {100, 320, 540})
    for (int v : {300, 400, 470}) {
      // Ray through the pixel, hit with the table top z = -0.05.
      const Eigen::Vector3d dir = f.T_base_camera.linear() * k.backproject(u, v, 1.0);
      const Eigen::Vector3d o = f.T_base_camera.translation();
      const double t = (-0.05 - o.z()) / dir.z();
      const Eigen::Vector3d hit = o + t * dir;
      if (hit.x() < 0.25 || hit.x() > 0.95 || std::abs(hit.y()) > 0.55) continue;  // off the table
      const float z = f.depth.at<float>(v, u);
      if (!std::isfinite(z) || std::abs(z - t) > 0.05) continue;  // something else in the way
      EXPECT_NEAR(z, t, 0.001) << u << "," << v;
      ++checked;
    }
  EXPECT_GE(checked, 4);
}

TEST(Sim, AKnownPointProjectsWhereItIsSeen) {
  SimCell cell = makeCell(2);
  const Eigen::Vector3d base = cell.placeObject("water_bottle");
  const RgbdFrame f = cell.grab(false);
  const Eigen::Vector3d axis_mid = base + Eigen::Vector3d(0, 0, 0.115);
  const Eigen::Vector3d p = f.T_base_camera.inverse() * axis_mid;
  const Eigen::Vector2d px = f.intrinsics.project(p);
  ASSERT_TRUE(f.intrinsics.contains(px.x(), px.y()));
  const float z = f.depth.at<float>(int(std::lround(px.y())), int(std::lround(px.x())));
  // The ray to the axis meets the bottle's front r before the axis,
  // horizontally: z_front = z_axis (1 - r / h), h = horizontal distance to the axis.
  const Eigen::Vector3d cam = f.T_base_camera.translation();
  const double h = (axis_mid - cam).head<2>().norm();
  EXPECT_NEAR(z, p.z() * (1 - 0.035 / h), 0.003);
  // Intrinsics agree with the 45-degree vertical field of view.
  EXPECT_NEAR(f.intrinsics.fy, 240.0 / std::tan(22.5 * M_PI / 180), 1e-6);
}

TEST(Sim, ObjectsInViewAreWhereTheFrameShowsThemAndOcclusionLowersTheirSeenFraction) {
  SimCell cell = makeCell(2);
  const Eigen::Vector3d base = cell.placeObject("soda_can");
  cell.world().step(50);  // settled on the table
  const std::vector<ObjectInView> alone = cell.objectsInView({"soda_can"});
  ASSERT_EQ(alone.size(), 1u);
  const ObjectInView& can = alone[0];
  EXPECT_NEAR(can.radius_m, 0.033, 1e-9);
  EXPECT_NEAR(can.height_m, 0.122, 1e-9);
  EXPECT_GT(can.visible_fraction, 0.9);
  EXPECT_GT(can.visible_px, 500);
  const RgbdFrame f = cell.grab(false);
  const Eigen::Isometry3d T_camera_base = f.T_base_camera.inverse();
  EXPECT_LT((can.base_m - T_camera_base * base).norm(), 0.005);                             // where it was placed
  EXPECT_NEAR(can.axis.dot(T_camera_base.linear() * Eigen::Vector3d::UnitZ()), 1.0, 1e-3);  // upright
  // Its mid-height point seen through its axis: the front of the can, r nearer.
  const Eigen::Vector3d mid = can.base_m + 0.061 * can.axis;
  const Eigen::Vector2d px = f.intrinsics.project(mid);
  const float z = f.depth.at<float>(int(std::lround(px.y())), int(std::lround(px.x())));
  EXPECT_NEAR(z, mid.z() - 0.033, 0.01);
  // The bottle put between the camera and the can, 12 cm in front of it: it
  // hides most of the can and is itself all seen.
  mjModel* m = cell.world().model();
  mjData* d = cell.world().data();
  const int j = mj_name2id(m, mjOBJ_JOINT, "water_bottle");
  const Eigen::Vector3d cam = f.T_base_camera.translation();
  Eigen::Vector3d towards = cam - base;
  towards.z() = 0;
  const Eigen::Vector3d at = base + 0.12 * towards.normalized();
  const int a = m->jnt_qposadr[j];
  d->qpos[a] = at.x(), d->qpos[a + 1] = at.y(), d->qpos[a + 2] = base.z() + 0.001;
  d->qpos[a + 3] = 1, d->qpos[a + 4] = d->qpos[a + 5] = d->qpos[a + 6] = 0;
  mj_forward(m, d);
  const std::vector<ObjectInView> both = cell.objectsInView({"soda_can", "water_bottle"});
  EXPECT_LT(both[0].visible_fraction, 0.5 * can.visible_fraction) << "the can behind the bottle";
  EXPECT_GT(both[1].visible_fraction, 0.9) << "the bottle in front";
  EXPECT_THROW(cell.objectsInView({"teapot"}), Error);
}

TEST(Sim, SameSeedSameFrames) {
  SimCell a = makeCell(9), b = makeCell(9), c = makeCell(10);
  const Eigen::Vector3d pa = a.placeObject("soda_can");
  EXPECT_EQ(pa, b.placeObject("soda_can"));
  EXPECT_NE(pa, c.placeObject("soda_can"));
  const RgbdFrame fa = a.grab(), fb = b.grab();
  EXPECT_EQ(cv::norm(fa.color, fb.color, cv::NORM_INF), 0.0);
  cv::Mat da = fa.depth.clone(), db = fb.depth.clone();
  cv::patchNaNs(da, -1);
  cv::patchNaNs(db, -1);
  EXPECT_EQ(cv::norm(da, db, cv::NORM_INF), 0.0);
}

TEST(Sim, MujocoErrorsThrowInsteadOfWaitingOnStdin) {
  SimCell cell = makeCell(1);  // installs the handlers
  EXPECT_ERROR_MENTIONS(mju_error("simulated failure"), "MuJoCo error", "simulated failure");
}

TEST(Sim, MissingOrInvalidSceneNamesTheFile) {
  TempDir dir;
  EXPECT_ERROR_MENTIONS(MujocoWorld(dir / "none.xml"), "none.xml", "no such MJCF");
  std::ofstream(dir / "bad.xml") << "<mujoco><worldbody><geom type='sphere'/></worldbody><bogus/></mujoco>";
  EXPECT_ERROR_MENTIONS(MujocoWorld(dir / "bad.xml"), "bad.xml", "invalid MJCF");
  SimCell cell = makeCell(1);
  EXPECT_ERROR_MENTIONS(cell.world().cameraId("nope"), "no camera named 'nope'");
  EXPECT_ERROR_MENTIONS(cell.placeObject("teapot"), "teapot", "water_bottle");
}

TEST(Sim, ConfigErrorsNameFileAndField) {
  TempDir dir;
  for (const char* f : {"objects.yaml", "sim.yaml"}) {
    std::ifstream in(kConfigs + "/" + f);
    std::string t((std::istreambuf_iterator<char>(in)), {});
    if (std::string(f) == "sim.yaml") t.replace(t.find("diameter_m: 0.20"), 16, "diameter_m: -1");
    std::ofstream(dir / f) << t;
  }
  EXPECT_ERROR_MENTIONS(loadSimConfig(dir.path().string()), "sim.yaml", "placement.diameter_m");
}

// The worlds (configs/worlds/NAME.yaml): every field read as written; out-of-range
// values, unknown keys and unknown worlds named.
TEST(SimWorld, WorldsAreLoadedFieldByField) {
  EXPECT_EQ(worldNames(kConfigs), (std::vector<std::string>{"harsh", "paper"}));
  const SimConfig h = loadSimConfig(kConfigs);  // harsh is the default
  EXPECT_EQ(h.world, "harsh");
  EXPECT_DOUBLE_EQ(h.arm_error.sigma_m, 0.0188);
  EXPECT_DOUBLE_EQ(h.arm_error.drift_step_m, 0.002);
  EXPECT_DOUBLE_EQ(h.arm_error.drift_max_m, 0.010);
  EXPECT_DOUBLE_EQ(h.arm_error.correlation_length_m, 0.15);
  EXPECT_DOUBLE_EQ(h.arm_error.max_error_m, 0.0);
  EXPECT_EQ(h.arm_error.seed, 1u);
  EXPECT_DOUBLE_EQ(h.arm_error.orientation_error_deg, 2.0);
  EXPECT_DOUBLE_EQ(h.time.camera_latency_s, 0.100);  // issue 33: >= 60 ms and measured compute
  EXPECT_DOUBLE_EQ(h.time.compute_scale, 1.0);
  const JudgeParams hj = loadWorldJudge(kConfigs, "harsh");  // the referee's part of the world
  EXPECT_EQ(hj.touched_by, JudgeParams::Toucher::Arm);
  EXPECT_TRUE(hj.knock_over_fails);
  EXPECT_DOUBLE_EQ(hj.max_tilt_rad, 0.35);
  EXPECT_DOUBLE_EQ(hj.max_push_m, 0.06);
  EXPECT_EQ(hj.lift_success, JudgeParams::LiftSuccess::Risen);
  const SimConfig p = loadSimConfig(kConfigs, "paper");
  EXPECT_EQ(p.world, "paper");
  EXPECT_DOUBLE_EQ(p.arm_error.sigma_m, 0.0077);
  EXPECT_DOUBLE_EQ(p.arm_error.drift_step_m, 0.001);
  EXPECT_DOUBLE_EQ(p.arm_error.drift_max_m, 0.005);
  EXPECT_DOUBLE_EQ(p.arm_error.max_error_m, 0.030);
  EXPECT_DOUBLE_EQ(p.arm_error.orientation_error_deg, 0.0);
  EXPECT_DOUBLE_EQ(p.time.camera_latency_s, 0.067);
  EXPECT_DOUBLE_EQ(p.time.compute_scale, 2.0);
  const JudgeParams pj = loadWorldJudge(kConfigs, "paper");
  EXPECT_EQ(pj.touched_by, JudgeParams::Toucher::Gripper);
  EXPECT_FALSE(pj.knock_over_fails);
  EXPECT_EQ(pj.lift_success, JudgeParams::LiftSuccess::Held);  // the paper: only a fall fails the lift
  EXPECT_DOUBLE_EQ(pj.off_table_m, 0.01);
  // The world changes nothing else of the cell.
  EXPECT_EQ(p.scene_path, h.scene_path);
  EXPECT_EQ(p.placement_centre_m, h.placement_centre_m);
}

TEST(SimWorld, BadWorldsAreNamed) {
  EXPECT_ERROR_MENTIONS(loadSimConfig(kConfigs, "nosuch"), "unknown world 'nosuch'", "harsh, paper");
  EXPECT_ERROR_MENTIONS(loadSimConfig(kConfigs, "/nonexistent/w.yaml"), "/nonexistent/w.yaml", "does not exist");
  std::ifstream in(kConfigs + "/worlds/paper.yaml");
  const std::string yaml((std::istreambuf_iterator<char>(in)), {});
  const std::pair<const char*, const char*> cases[] = {{"sigma_m: 0.0077", "sigma_m: -0.01"},
                                                       {"drift_step_m: 0.001", "drift_step_m: 0.5"},
                                                       {"drift_max_m: 0.005", "drift_max_m: 0.3"},
                                                       {"correlation_length_m: 0.15", "correlation_length_m: 0"},
                                                       {"max_error_m: 0.030", "max_error_m: 2"},
                                                       {"seed: 1", "seed: -1"},
                                                       {"touched_by: gripper", "touched_by: elbow"},
                                                       {"knock_over_fails: false", "knock_over_fails: maybe"},
                                                       {"max_tilt_rad: 0.35", "max_tilt_rad: 4.0"},
                                                       {"max_push_m: 0.06", "max_push_m: 0"},
                                                       {"lift_success: held", "lift_success: high"},
                                                       {"off_table_m: 0.01", "off_table_m: -0.01"},
                                                       {"orientation_error_deg: 0", "orientation_error_deg: 45"},
                                                       {"latency_s: 0.067", "latency_s: -0.1"},
                                                       {"mode: measured", "mode: sometimes"},
                                                       {"scale: 2.0", "scale: 0"}};
  for (const auto& [from, to] : cases) {
    TempDir dir;
    std::string t = yaml;
    ASSERT_NE(t.find(from), std::string::npos) << from;
    t.replace(t.find(from), std::string(from).size(), to);
    const std::string file = dir / "w.yaml";
    std::ofstream(file) << t;
    const std::string key(to, std::string(to).find(':'));
    // The judge's fields are the referee's (loadWorldJudge), the arm's error the simulation's.
    const bool judge = key == "touched_by" || key == "knock_over_fails" || key == "max_tilt_rad" ||
                       key == "max_push_m" || key == "lift_success" || key == "off_table_m";
    if (judge)
      EXPECT_ERROR_MENTIONS(loadWorldJudge(kConfigs, file), "w.yaml", key);
    else
      EXPECT_ERROR_MENTIONS(loadSimConfig(kConfigs, file), "w.yaml", key);
  }
  TempDir dir;
  std::ofstream(dir / "w.yaml") << yaml << "gripper_slack_m: 0.02\n";
  EXPECT_ERROR_MENTIONS(loadSimConfig(kConfigs, dir / "w.yaml"), "w.yaml", "gripper_slack_m");
}

// The paper world's arm never misses by more than epsilon; the harsh one does.
TEST(SimWorld, PaperArmErrorIsBoundedByEpsilon) {
  for (const char* world : {"paper", "harsh"}) {
    SimConfig c = loadSimConfig(kConfigs, world);
    SimCell cell(c, loadObjectCatalog(kConfigs + "/objects.yaml"), 3);
    SimArm arm(cell.world(), c.arm_error, c.arm_motion);
    arm.reset(c.arm_home_rad);
    double worst = 0;
    for (int i = 0; i < 60; ++i) {
      Eigen::Isometry3d T = test::sideGrasp(Eigen::Vector3d(0.45 + 0.002 * (i % 7), -0.1 + 0.01 * (i % 20), 0.15));
      T.translation().x() += 0.3 * (i % 2);  // long moves renew the error
      try {
        arm.commandPose(T);
      } catch (const Error&) {
        continue;
      }
      worst = std::max(worst, arm.lastError().norm());  // the miss this move will end with
    }
    if (std::string(world) == "paper")
      EXPECT_LE(worst, 0.040 + 1e-12);
    else
      EXPECT_GT(worst, 0.040) << "the unbounded harsh arm should miss by more than 40 mm in 60 renewed moves";
  }
}

TEST(SimAssets, CylinderMeshHasWrappedTextureCoordinates) {
  const std::string obj = cylinderObj(16);
  int v = 0, vt = 0, f = 0;
  std::istringstream in(obj);
  std::string line;
  while (std::getline(in, line))
    v += line.rfind("v ", 0) == 0, vt += line.rfind("vt ", 0) == 0, f += line.rfind("f ", 0) == 0;
  EXPECT_EQ(v, 2 * 17 + 2);  // the seam column twice, plus the two cap centres
  EXPECT_EQ(vt, 2 * 17 + 1);
  EXPECT_EQ(f, 4 * 16);
  EXPECT_NE(obj.find("vt 1 1"), std::string::npos);  // u runs from 0 to 1 around
}

// configs/robot/arm.urdf (the controller's nominal model, KDL) against the MJCF the simulation
// runs: same joints, limits and gripper-basis pose at the zero, home and limit poses and at
// random joint vectors within the limits.
TEST(ArmKinematicsVsMjcf, ForwardKinematicsAgree) {
  const SimConfig cfg = loadSimConfig(kConfigs);
  MujocoWorld world(cfg.scene_path);
  const mjModel* m = world.model();
  mjData* d = world.data();
  const ArmKinematics k = ArmKinematics::fromUrdf(kConfigs + "/robot/arm.urdf", "arm_base", "gripper_basis");
  ASSERT_EQ(k.joints(), kArmJoints);
  int qadr[kArmJoints];
  for (int i = 0; i < kArmJoints; ++i) {
    const int j = world.jointId(kArmJointNames[i]);
    EXPECT_EQ(k.jointNames()[i], kArmJointNames[i]);
    EXPECT_DOUBLE_EQ(k.lower()[i], m->jnt_range[2 * j]) << kArmJointNames[i];
    EXPECT_DOUBLE_EQ(k.upper()[i], m->jnt_range[2 * j + 1]) << kArmJointNames[i];
    qadr[i] = m->jnt_qposadr[j];
  }
  const int site = world.siteId("gripper_basis"), elbow = world.bodyId("forearm");
  std::vector<Eigen::VectorXd> poses = {Eigen::VectorXd::Zero(kArmJoints), k.lower(), k.upper(),
                                        Eigen::Map<const Eigen::VectorXd>(cfg.arm_home_rad.data(), kArmJoints)};
  Eigen::VectorXd alternating = k.lower();
  for (int i = 1; i < kArmJoints; i += 2) alternating[i] = k.upper()[i];
  poses.push_back(alternating);
  std::mt19937_64 rng(2026);
  for (int s = 0; s < 250; ++s) {
    Eigen::VectorXd q(kArmJoints);
    for (int i = 0; i < kArmJoints; ++i) q[i] = std::uniform_real_distribution<double>(k.lower()[i], k.upper()[i])(rng);
    poses.push_back(q);
  }
  double worst_m = 0, worst_rad = 0, worst_elbow_m = 0;
  for (const Eigen::VectorXd& q : poses) {
    for (int i = 0; i < kArmJoints; ++i) d->qpos[qadr[i]] = q[i];
    mj_kinematics(m, d);
    Eigen::Isometry3d mj = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) mj.linear()(r, c) = d->site_xmat[9 * site + 3 * r + c];
    mj.translation() = Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * site);
    const Eigen::Isometry3d kdl = k.forward(q);
    worst_m = std::max(worst_m, (kdl.translation() - mj.translation()).norm());
    worst_rad = std::max(worst_rad, Eigen::AngleAxisd(kdl.linear().transpose() * mj.linear()).angle());
    worst_elbow_m = std::max(
        worst_elbow_m,
        (k.forward(q, "forearm").translation() - Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * elbow)).norm());
  }
  EXPECT_LT(worst_m, 0.001);
  EXPECT_LT(worst_rad, 0.001);
  EXPECT_LT(worst_elbow_m, 0.001);
  std::printf("URDF vs MJCF at %zu joint vectors: worst gripper-basis error %.3g m, %.3g rad; elbow %.3g m\n",
              poses.size(), worst_m, worst_rad, worst_elbow_m);
  RecordProperty("worst_position_m", std::to_string(worst_m));
  RecordProperty("worst_rotation_rad", std::to_string(worst_rad));
}

TEST(SimArm, InverseKinematicsRoundTripAndErrorStatistics) {
  SimConfig cfg = loadSimConfig(kConfigs);
  SimCell cell(cfg, loadObjectCatalog(kConfigs + "/objects.yaml"), 4);
  cell.placeObject("water_bottle");
  // In front of the placement circle: the fingers (0.13 m long) stop short of any bottle in it.
  const Eigen::Isometry3d T = vsgrasp::test::sideGrasp({0.40, 0.05, 0.15});
  // Nominal kinematics: inverse then forward gives the pose back.
  ArmErrorParams exact;
  exact.sigma_m = exact.drift_step_m = 0;
  SimArm arm(cell.world(), exact, cfg.arm_motion);
  // The nominal model is the URDF: a missing one names the file and the field.
  ArmMotionParams no_urdf = cfg.arm_motion;
  no_urdf.urdf_path = kConfigs + "/robot/none.urdf";
  EXPECT_ERROR_MENTIONS(SimArm(cell.world(), exact, no_urdf), "sim.yaml arm.urdf", "none.urdf");
  const ArmJoints q = arm.inverse(T, toArmJoints(arm.state().commanded, "test"));
  EXPECT_LT((arm.forward(q).translation() - T.translation()).norm(), 0.002);
  // With no injected error the servos land within a centimetre.
  arm.commandPose(T);
  for (int k = 0; k < 100 && arm.state().moving; ++k) cell.world().step(100);
  EXPECT_LT((arm.truePose().translation() - T.translation()).norm(), 0.01);
  EXPECT_FALSE(arm.state().moving);
  // Out of reach is an error naming the problem, not a silent pose.
  Eigen::Isometry3d far = T;
  far.translation() = Eigen::Vector3d(2.0, 0, 0.2);
  EXPECT_ERROR_MENTIONS(arm.commandPose(far), "out of reach");
  // The injected error: fresh per move, mean |e| = sigma 2 sqrt(2 / pi) (30 mm by default).
  SimArm noisy(cell.world(), cfg.arm_error, cfg.arm_motion);
  double sum = 0;
  const int moves = 200;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Isometry3d across = T;  // 35 cm away: the error renews on the way
  across.translation() += Eigen::Vector3d(0, -0.25, 0.25);
  for (int i = 0; i < moves; ++i) {
    noisy.commandPose(across);
    noisy.commandPose(T);
    if (i == 0) first = noisy.lastError();
    sum += noisy.lastError().norm();
  }
  const double expected = cfg.arm_error.sigma_m * 2 * std::sqrt(2 / M_PI);
  EXPECT_NEAR(sum / moves, expected, 0.15 * expected);
  noisy.commandPose(across);
  noisy.commandPose(T);
  EXPECT_GT((noisy.lastError() - first).norm(), 1e-3) << "the error is not repeatable";
  // A 1 cm correction keeps most of the error: small moves are what visual servoing relies on.
  const Eigen::Vector3d before = noisy.lastError();
  Eigen::Isometry3d nudged = T;
  nudged.translation().x() += 0.01;
  noisy.commandPose(nudged);
  EXPECT_LT((noisy.lastError() - before).norm(), 0.2 * before.norm() + 0.002);
}

TEST(SimPhysics, CentredGraspLiftsTheBottleFifteenCentimetresWithoutSlip) {
  SimCell cell = makeCell(5);
  const Eigen::Vector3d base = cell.placeObject("water_bottle");
  cell.world().step(100);
  ArmErrorParams exact;
  exact.sigma_m = exact.drift_step_m = 0;
  SimArm arm(cell.world(), exact, loadSimConfig(kConfigs).arm_motion);
  const int body = cell.world().bodyId("water_bottle");
  auto bottle = [&] {
    const double* p = cell.world().data()->xpos + 3 * body;
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  // A side grasp perpendicular to the axis, below the centre of mass (0.4 kg).
  Eigen::Isometry3d T = vsgrasp::test::sideGrasp(Eigen::Vector3d::Zero());
  const Eigen::Vector3d grasp(base.x() - 0.035, base.y(), base.z() + 0.09);
  auto go = [&](const Eigen::Vector3d& p, double seconds) {
    T.translation() = p;
    arm.commandPose(T);
    cell.world().step(int(seconds / 0.002));
    for (int k = 0; k < 100 && arm.state().moving; ++k) cell.world().step(50);
  };
  arm.commandGripper(0.11);
  go({0.42, base.y(), 0.22}, 2.0);
  go(grasp + Eigen::Vector3d(-0.15, 0, 0.10), 1.5);
  go(grasp + Eigen::Vector3d(-0.15, 0, 0), 1.0);
  go(grasp, 1.5);
  EXPECT_LT((bottle().head<2>() - base.head<2>()).norm(), 0.02) << "the approach must not knock the bottle over";
  arm.commandGripper(0.06);  // slightly less than the 70 mm diameter
  cell.world().step(500);
  const Eigen::Vector3d before = bottle();
  const double rel_before = before.z() - arm.truePose().translation().z();
  for (int k = 1; k <= 30; ++k) go(grasp + Eigen::Vector3d(0, 0, 0.005 * k), 0.05);  // lift 15 cm in 5 mm steps
  cell.world().step(500);
  const Eigen::Vector3d after = bottle();
  const double slip = (after.z() - arm.truePose().translation().z()) - rel_before;
  EXPECT_GT(after.z() - before.z(), 0.12) << "lifted";
  EXPECT_LT(std::abs(slip), 0.005) << "slip in the fingers";
  // The contacts are observable: both fingers touch the bottle.
  const mjModel* m = cell.world().model();
  const mjData* d = cell.world().data();
  bool left = false, right = false;
  for (int i = 0; i < d->ncon; ++i) {
    const int b1 = m->geom_bodyid[d->contact[i].geom1], b2 = m->geom_bodyid[d->contact[i].geom2];
    const int other = b1 == body ? b2 : b2 == body ? b1 : -1;
    left = left || other == cell.world().bodyId("finger_left");
    right = right || other == cell.world().bodyId("finger_right");
  }
  EXPECT_TRUE(left && right);
}

// Distractors stand on the table around the placement circle, never touching it,
// each other or the approach corridor; the target's placement is what it is without them.
TEST(SimWorld, DistractorsKeepTheirDistance) {
  const SimConfig c = loadSimConfig(kConfigs);
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  const std::vector<std::string> others = {"soda_can", "coffee_can", "mug", "detergent_bottle"};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SimCell plain(c, objects, seed), cluttered(c, objects, seed);
    const Eigen::Vector3d target = plain.placeObject("water_bottle");
    ASSERT_EQ(cluttered.placeObject("water_bottle"), target) << "the target draws first, as without distractors";
    const std::vector<Eigen::Vector3d> at = cluttered.placeDistractors(others, target);
    ASSERT_EQ(at.size(), others.size());
    const Eigen::Vector2d centre = c.placement_centre_m, t = target.head<2>();
    for (std::size_t i = 0; i < at.size(); ++i) {
      const double r = objects.find(others[i]).diameter_m / 2;
      const Eigen::Vector2d p = at[i].head<2>();
      EXPECT_GE((p - centre).norm(), c.placement_diameter_m / 2 + r + SimCell::kPlacementGapM - 1e-9) << others[i];
      EXPECT_LE((p - centre).norm(), c.placement_diameter_m / 2 + c.distractor_ring_m + 1e-9) << others[i];
      const double s = std::clamp(p.dot(t) / t.squaredNorm(), 0.0, 1.0);
      EXPECT_GE((p - s * t).norm(), c.distractor_corridor_half_width_m + r - 1e-9) << others[i] << " in the corridor";
      EXPECT_LE(std::abs(p.x() - 0.60), 0.40 - r + 1e-9) << "on the table";
      EXPECT_LE(std::abs(p.y()), 0.60 - r + 1e-9) << "on the table";
      for (std::size_t j = 0; j < i; ++j)
        EXPECT_GE((p - at[j].head<2>()).norm(), r + objects.find(others[j]).diameter_m / 2 + SimCell::kPlacementGapM);
      // The body is really there (MuJoCo's free joint).
      const double* x = cluttered.world().data()->xpos + 3 * cluttered.world().bodyId(others[i]);
      EXPECT_NEAR(x[0], p.x(), 1e-6);
      EXPECT_NEAR(x[1], p.y(), 1e-6);
    }
  }
  SimCell cell(c, objects, 1);
  const Eigen::Vector3d target = cell.placeObject("water_bottle");
  EXPECT_ERROR_MENTIONS(cell.placeDistractors({"teapot"}, target), "teapot");
}

namespace {
// One sim.yaml text replacement and the field its error must name.
struct BadSimYaml {
  const char* from;
  const char* to;
  const char* field;
};
// Each case on its own copy of the configs' sim.yaml: loading it fails naming sim.yaml and the field.
void expectNamedErrors(std::initializer_list<BadSimYaml> cases) {
  std::ifstream in(kConfigs + "/sim.yaml");
  const std::string yaml((std::istreambuf_iterator<char>(in)), {});
  for (const BadSimYaml& k : cases) {
    TempDir dir;
    std::string t = yaml;
    ASSERT_NE(t.find(k.from), std::string::npos) << k.from;
    t.replace(t.find(k.from), std::string(k.from).size(), k.to);
    std::ofstream(dir / "sim.yaml") << t;
    std::filesystem::copy(kConfigs + "/worlds", dir / "worlds");
    EXPECT_ERROR_MENTIONS(loadSimConfig(dir.path().string()), "sim.yaml", k.field);
  }
}
}  // namespace

// sim.yaml's database and distractor fields: read as written, bad values named.
TEST(SimWorld, DatabaseAndDistractorFieldsAreReadAndRangeChecked) {
  const SimConfig c = loadSimConfig(kConfigs);
  EXPECT_TRUE(c.database_all_objects);
  EXPECT_DOUBLE_EQ(c.distractor_ring_m, 0.20);
  EXPECT_DOUBLE_EQ(c.distractor_corridor_half_width_m, 0.12);
  expectNamedErrors(
      {{"database_all_objects: true", "database_all_objects: some", "database_all_objects"},
       {"ring_m: 0.20", "ring_m: 0", "distractors.ring_m"},
       {"corridor_half_width_m: 0.12", "corridor_half_width_m: -0.1", "distractors.corridor_half_width_m"}});
}

// sim.yaml's arm fields of the IK's joint-limit avoidance and of blending mid-move requests:
// read as written, bad values named.
TEST(SimWorld, ArmLimitAvoidanceAndBlendFieldsAreReadAndRangeChecked) {
  const SimConfig c = loadSimConfig(kConfigs);
  EXPECT_DOUBLE_EQ(c.arm_motion.joint_limit_gain, 0.05);
  EXPECT_DOUBLE_EQ(c.arm_motion.joint_limit_margin_rad, 0.3);
  EXPECT_DOUBLE_EQ(c.arm_motion.blend_distance_m, 0.05);
  expectNamedErrors({{"joint_limit_gain: 0.05", "joint_limit_gain: -0.1", "arm.joint_limit_gain"},
                     {"joint_limit_margin_rad: 0.3", "joint_limit_margin_rad: 0", "arm.joint_limit_margin_rad"},
                     {"blend_distance_m: 0.05", "blend_distance_m: 0.5", "arm.blend_distance_m"},
                     {"blend_distance_m: 0.05", "blend_distance_m: near", "arm.blend_distance_m"}});
}

// The scene's objects and fingers are written in the MJCF too; objects.yaml and
// robot.yaml are their source, and a disagreement is named and refused.
TEST(SimScene, ObjectsAndFingersAgreeWithTheConfigs) {
  const SimConfig c = loadSimConfig(kConfigs);
  const MujocoWorld world(c.scene_path);
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  const std::vector<std::string> object_problems = sceneObjectMismatches(world, objects);
  EXPECT_TRUE(object_problems.empty()) << ::testing::PrintToString(object_problems);
  const std::vector<std::string> finger_problems =
      sceneGripperMismatches(world, loadRobotModel(kConfigs + "/robot.yaml").gripper);
  EXPECT_TRUE(finger_problems.empty()) << ::testing::PrintToString(finger_problems);
  EXPECT_EQ(c.arm_motion.gripper.max_opening_m, loadRobotModel(kConfigs + "/robot.yaml").gripper.max_opening_m);
}

TEST(SimScene, AnObjectThatDisagreesIsNamedAndTheCellRefusesIt) {
  const SimConfig c = loadSimConfig(kConfigs);
  const MujocoWorld world(c.scene_path);
  ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  ObjectSpec& can = objects.objects[1];
  ASSERT_EQ(can.name, "soda_can");
  can.mass_kg += 0.01;
  can.height_m += 0.002;
  const std::vector<std::string> problems = sceneObjectMismatches(world, objects);
  const std::string all = ::testing::PrintToString(problems);
  EXPECT_NE(all.find("soda_can mass (kg): scene 0.35, config 0.36"), std::string::npos) << all;
  EXPECT_NE(all.find("soda_can collision cylinder half height"), std::string::npos) << all;
  EXPECT_NE(all.find("soda_can visual mesh"), std::string::npos) << all;
  EXPECT_EQ(all.find("water_bottle"), std::string::npos) << all;
  EXPECT_ERROR_MENTIONS(SimCell(c, objects, 1), c.scene_path, "disagrees with objects.yaml", "soda_can mass");
  objects.objects.pop_back();  // detergent_bottle: in the scene, no longer in the catalog
  EXPECT_NE(::testing::PrintToString(sceneObjectMismatches(world, objects)).find("detergent_bottle: a free body"),
            std::string::npos);
}

TEST(SimScene, FingersThatDisagreeWithRobotYamlAreRefusedByTheArm) {
  const SimConfig c = loadSimConfig(kConfigs);
  SimCell cell(c, loadObjectCatalog(kConfigs + "/objects.yaml"), 1);
  ArmMotionParams motion = c.arm_motion;
  motion.gripper.max_opening_m = 0.12;
  motion.gripper.finger_length_m = 0.07;
  const std::string all = ::testing::PrintToString(sceneGripperMismatches(cell.world(), motion.gripper));
  EXPECT_NE(all.find("finger_left travel from open, upper end (m): max_opening_m / 2: scene 0.055, config 0.06"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("finger_right length (m): finger_length_m"), std::string::npos) << all;
  EXPECT_ERROR_MENTIONS(SimArm(cell.world(), c.arm_error, motion), "disagrees with robot.yaml gripper", "finger_left");
  motion.gripper = {};
  EXPECT_ERROR_MENTIONS(SimArm(cell.world(), c.arm_error, motion), "robot.yaml gripper");
}

// The fingers open to robot.yaml's max_opening_m and close each by half the rest.
TEST(SimScene, TheGripperOpeningIsRobotYamlsOpening) {
  const SimConfig c = loadSimConfig(kConfigs);
  SimCell cell(c, loadObjectCatalog(kConfigs + "/objects.yaml"), 1);
  SimArm arm(cell.world(), c.arm_error, c.arm_motion);
  arm.reset(c.arm_home_rad);
  const mjData* d = cell.world().data();
  const int left = cell.world().actuatorId("finger_left"), right = cell.world().actuatorId("finger_right");
  EXPECT_DOUBLE_EQ(d->ctrl[left], 0.0);  // fully open
  arm.commandGripper(0.06);
  EXPECT_NEAR(d->ctrl[left], (c.arm_motion.gripper.max_opening_m - 0.06) / 2, 1e-12);
  EXPECT_NEAR(d->ctrl[right], d->ctrl[left], 1e-12);
  arm.commandGripper(0.0);
  EXPECT_NEAR(d->ctrl[left], c.arm_motion.gripper.max_opening_m / 2, 1e-12);  // the joint's range, no further
  EXPECT_DOUBLE_EQ(arm.state().gripper_width_m, 0.0);
}
