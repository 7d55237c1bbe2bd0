// ArmKinematics on configs/robot/arm.urdf: no simulator involved.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/arm_kinematics.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

namespace {
const std::string kUrdf = std::string(VSGRASP_CONFIG_DIR) + "/robot/arm.urdf";

ArmKinematics arm() { return ArmKinematics::fromUrdf(kUrdf, "arm_base", "gripper_basis"); }

// Uniform within the limits, shrunk by `margin` rad at both ends.
Eigen::VectorXd randomJoints(const ArmKinematics& k, std::mt19937_64& rng, double margin = 0) {
  Eigen::VectorXd q(k.joints());
  for (int i = 0; i < k.joints(); ++i)
    q[i] = std::uniform_real_distribution<double>(k.lower()[i] + margin, k.upper()[i] - margin)(rng);
  return q;
}

double angleBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
}  // namespace

TEST(ArmKinematics, ReadsJointsLimitsAndTheStretchedOutPose) {
  const ArmKinematics k = arm();
  ASSERT_EQ(k.joints(), 7);
  EXPECT_EQ(k.jointNames().front(), "j1_shoulder_yaw");
  EXPECT_EQ(k.jointNames().back(), "j7_wrist_roll");
  EXPECT_DOUBLE_EQ(k.lower()[3], -2.4);  // the elbow's range
  EXPECT_DOUBLE_EQ(k.upper()[6], 2.9);   // the wrist roll's
  // Zero pose: every link along +z, 0.10 + 0.05 + 4 x 0.20 + 0.04 + 0.05 = 1.04 m up;
  // G is turned half a turn about x (z_G points back down the arm).
  const Eigen::Isometry3d T = k.forward(Eigen::VectorXd::Zero(7));
  EXPECT_LT((T.translation() - Eigen::Vector3d(0, 0, 1.04)).norm(), 1e-12);
  EXPECT_LT((T.linear().col(2) + Eigen::Vector3d::UnitZ()).norm(), 1e-6);
  EXPECT_LT((T.linear().col(0) - Eigen::Vector3d::UnitX()).norm(), 1e-6);
  // The elbow joint sits 0.10 + 0.05 + 0.40 m up; turning the shoulder pitch by 90 degrees
  // (about +y) lays the arm along +x.
  EXPECT_LT((k.forward(Eigen::VectorXd::Zero(7), "forearm").translation() - Eigen::Vector3d(0, 0, 0.55)).norm(), 1e-12);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[1] = M_PI / 2;
  EXPECT_LT((k.forward(q).translation() - Eigen::Vector3d(0.89, 0, 0.15)).norm(), 1e-9);
}

TEST(ArmKinematics, BadUrdfNamesTheFileAndUnknownLinksNameTheLink) {
  TempDir dir;
  EXPECT_ERROR_MENTIONS(ArmKinematics::fromUrdf(dir / "missing.urdf", "arm_base", "gripper_basis"),
                        dir / "missing.urdf");
  // Truncated mid-element, as an interrupted copy would leave it.
  std::ifstream in(kUrdf);
  const std::string full((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  write(dir / "truncated.urdf", full.substr(0, full.find("j4_elbow") + 20));
  EXPECT_ERROR_MENTIONS(ArmKinematics::fromUrdf(dir / "truncated.urdf", "arm_base", "gripper_basis"),
                        dir / "truncated.urdf");
  write(dir / "empty.urdf", "");
  EXPECT_ERROR_MENTIONS(ArmKinematics::fromUrdf(dir / "empty.urdf", "arm_base", "gripper_basis"), dir / "empty.urdf");
  EXPECT_ERROR_MENTIONS(ArmKinematics::fromUrdf(kUrdf, "arm_base", "gripper"), kUrdf, "'gripper'");
  EXPECT_ERROR_MENTIONS(ArmKinematics::fromUrdf(kUrdf, "base_link", "gripper_basis"), "'base_link'");
  EXPECT_ERROR_MENTIONS(ArmKinematics::fromUrdf(kUrdf, "arm_base", "arm_base"), "no chain", "'arm_base'");
  // A link of the chain asked for by name must be on it.
  EXPECT_ERROR_MENTIONS(arm().forward(Eigen::VectorXd::Zero(7), "elbow"), "'elbow'");
}

TEST(ArmKinematics, WrongJointVectorSizeOrNonFiniteAnglesAreErrors) {
  const ArmKinematics k = arm();
  EXPECT_ERROR_MENTIONS(k.forward(Eigen::VectorXd::Zero(6)), "6 values", "7 joints");
  EXPECT_ERROR_MENTIONS(k.jacobian(Eigen::VectorXd::Zero(8)), "8 values");
  EXPECT_ERROR_MENTIONS(k.inverse(k.forward(Eigen::VectorXd::Zero(7)), Eigen::VectorXd::Zero(3)), "IK seed",
                        "3 values");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[4] = NAN;
  EXPECT_ERROR_MENTIONS(k.forward(q), "j5_forearm_roll", "not finite");
}

TEST(ArmKinematics, JacobiansMatchFiniteDifferencesOfTheForwardKinematics) {
  const ArmKinematics k = arm();
  std::mt19937_64 rng(11);
  const double h = 1e-6;
  for (int s = 0; s < 20; ++s) {
    const Eigen::VectorXd q = randomJoints(k, rng);
    const Eigen::Matrix<double, 6, Eigen::Dynamic> J = k.jacobian(q);
    const Eigen::Matrix<double, 3, Eigen::Dynamic> Je = k.positionJacobian(q, "forearm");
    for (int i = 0; i < 7; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h, qm[i] -= h;
      const Eigen::Vector3d v = (k.forward(qp).translation() - k.forward(qm).translation()) / (2 * h);
      const Eigen::AngleAxisd w(k.forward(qp).linear() * k.forward(qm).linear().transpose());
      EXPECT_LT((J.col(i).head<3>() - v).norm(), 1e-6) << "tip linear, joint " << i;
      EXPECT_LT((J.col(i).tail<3>() - w.angle() / (2 * h) * w.axis()).norm(), 1e-6) << "tip angular, joint " << i;
      const Eigen::Vector3d ve =
          (k.forward(qp, "forearm").translation() - k.forward(qm, "forearm").translation()) / (2 * h);
      EXPECT_LT((Je.col(i) - ve).norm(), 1e-6) << "elbow, joint " << i;
    }
    EXPECT_EQ(Je.rightCols(4).norm(), 0.0) << "j4..j7 do not move the elbow joint";
  }
}

TEST(ArmKinematics, InverseOfForwardComesBackWithinTwoMillimetres) {
  const ArmKinematics k = arm();
  std::mt19937_64 rng(5);
  IkOptions elbow;
  elbow.elbow_gain = 0.05;
  elbow.elbow_link = "forearm";
  const int poses = 200;
  for (int s = 0; s < poses; ++s) {
    // A reachable pose, and a seed up to 0.3 rad away per joint (the controller's steps are smaller).
    const Eigen::VectorXd q = randomJoints(k, rng, 0.3);
    const Eigen::Isometry3d T = k.forward(q);
    Eigen::VectorXd seed = q;
    for (int i = 0; i < 7; ++i) seed[i] += std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
    for (const IkOptions& o : {IkOptions{}, elbow}) {
      try {
        const Eigen::VectorXd sol = k.inverse(T, seed, o);
        const Eigen::Isometry3d back = k.forward(sol);
        EXPECT_LT((back.translation() - T.translation()).norm(), 0.002) << "pose " << s;
        EXPECT_LT(angleBetween(back, T), 0.05) << "pose " << s;
        EXPECT_TRUE(((sol - k.lower()).array() >= 0).all() && ((k.upper() - sol).array() >= 0).all());
      } catch (const OutOfReach& e) {
        ADD_FAILURE() << "pose " << s << (o.elbow_gain > 0 ? " with" : " without") << " elbow preference: " << e.what();
      }
    }
  }
}

TEST(ArmKinematics, ElbowPreferenceMovesTheElbowAlongElbowAwayNotTheGripper) {
  // From the ready pose to side grasps in front of the arm, as the controller's IK restarts do.
  // The preference acts only while the IK iterates, so its effect grows with the gain.
  const ArmKinematics k = arm();
  Eigen::VectorXd ready(7);
  ready << 0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0;
  std::vector<double> mean_dy;
  for (double gain : {0.05, 0.5}) {
    IkOptions elbow;
    elbow.elbow_gain = gain;
    elbow.elbow_link = "forearm";
    int both = 0;
    double dy = 0;
    for (double x : {0.45, 0.55, 0.65})
      for (double y : {-0.15, 0.0, 0.15})
        for (double z : {0.0, 0.15}) {
          const Eigen::Isometry3d T = vsgrasp::test::sideGrasp({x, y, z});
          try {
            const Eigen::VectorXd plain = k.inverse(T, ready), pref = k.inverse(T, ready, elbow);
            EXPECT_LT((k.forward(pref).translation() - T.translation()).norm(), 0.002);
            dy += k.forward(pref, "forearm").translation().y() - k.forward(plain, "forearm").translation().y();
            ++both;
          } catch (const OutOfReach&) {
          }
        }
    EXPECT_GE(both, 12) << "gain " << gain;
    mean_dy.push_back(dy / std::max(both, 1));
    std::printf("elbow preference gain %.2f: elbow %.1f mm further along -y on average (%d grasps)\n", gain,
                -1000 * mean_dy.back(), both);
  }
  EXPECT_LT(mean_dy[0], 0.0);
  EXPECT_LT(mean_dy[1], mean_dy[0] - 0.005);
}

TEST(ArmKinematics, JointLimitAvoidanceStepsOffTheLimitsWithoutMovingTheGripper) {
  // Seeds with the forearm roll (j5) on its limit, as the controller's waypoints left it:
  // plain least squares leaves the joint clamped there, the null-space step takes it off.
  const ArmKinematics k = arm();
  std::mt19937_64 rng(11);
  IkOptions avoid;
  avoid.limit_gain = 0.05;
  int solved = 0, on_limit_plain = 0, on_limit_avoid = 0;
  for (int s = 0; s < 100; ++s) {
    const Eigen::VectorXd q = randomJoints(k, rng, 0.3);
    Eigen::Isometry3d T = k.forward(q);
    T.translation() += Eigen::Vector3d(0.02, -0.01, 0.01);  // a step away: the IK must iterate
    Eigen::VectorXd seed = q;
    seed[4] = k.upper()[4];
    try {
      const Eigen::VectorXd plain = k.inverse(T, seed), off = k.inverse(T, seed, avoid);
      EXPECT_LT((k.forward(off).translation() - T.translation()).norm(), 0.002) << "pose " << s;
      EXPECT_LT(angleBetween(k.forward(off), T), 0.05) << "pose " << s;
      ++solved;
      on_limit_plain += k.upper()[4] - plain[4] < 1e-3;
      on_limit_avoid += k.upper()[4] - off[4] < 1e-3;
    } catch (const OutOfReach&) {
    }
  }
  std::printf("j5 left on its limit: %d of %d solutions plain, %d with limit avoidance\n", on_limit_plain, solved,
              on_limit_avoid);
  EXPECT_GE(solved, 50);
  EXPECT_GE(on_limit_plain, solved / 6) << "the seeds no longer hold j5 on its limit";
  EXPECT_LE(on_limit_avoid, on_limit_plain / 4);
  IkOptions bad;
  bad.limit_margin_rad = 0;
  EXPECT_ERROR_MENTIONS(k.inverse(k.forward(Eigen::VectorXd::Zero(7)), Eigen::VectorXd::Zero(7), bad),
                        "limit_margin_rad");
}

TEST(ArmKinematics, OutOfReachIsRefusedWhenStrictAndBestEffortOtherwise) {
  const ArmKinematics k = arm();
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(2.0, 0, 0.2);
  const Eigen::VectorXd seed = Eigen::VectorXd::Zero(7);
  EXPECT_ERROR_MENTIONS(k.inverse(far, seed), "out of reach");
  IkOptions loose;
  loose.strict = false;
  const Eigen::VectorXd q = k.inverse(far, seed, loose);
  // Best effort: the arm stretched towards the target, about 2 - 1.04 m short of it.
  EXPECT_GT(k.forward(q).translation().x(), 0.8);
  IkOptions bad;
  bad.elbow_gain = 0.05;
  bad.elbow_link = "no_such_link";
  EXPECT_ERROR_MENTIONS(k.inverse(far, seed, bad), "'no_such_link'");
}
