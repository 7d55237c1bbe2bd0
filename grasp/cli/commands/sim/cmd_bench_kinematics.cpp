// `vsgrasp bench kinematics`: time per call of the controller's nominal forward
// and inverse kinematics, ArmKinematics (configs/robot/arm.urdf, Orocos KDL)
// against the MuJoCo path SimArm used before (mj_kinematics / mj_jacSite on a
// scratch mjData of the MJCF), and how far the two IK answers are apart. The
// MuJoCo path here is the peer, as PCL is in `bench segment`.
#include <nlohmann/json.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <random>

#include "command_registry.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/drivers/arm_kinematics.h"
#include "vsgrasp/sim/mujoco_kinematics.h"
#include "vsgrasp/sim/mujoco_world.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_config.h"

namespace vsgrasp::cli {

namespace {

struct BenchKinematicsOptions : CommonOptions {
  int poses = 500;
};

double angleBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

void runBenchKinematics(const BenchKinematicsOptions& o) {
  const SimConfig sim = loadSimConfig(o.config_dir);
  MujocoWorld world(sim.scene_path);
  MujocoKinematics mj(world, sim.arm_motion);
  const ArmKinematics kdl = ArmKinematics::fromUrdf(sim.arm_motion.urdf_path, "arm_base", "gripper_basis");
  IkOptions ik;
  ik.strict = false;
  ik.elbow_gain = sim.arm_motion.elbow_preference_gain;
  ik.elbow_link = "forearm";
  ik.elbow_away = sim.arm_motion.elbow_away;
  // Reachable targets (forward of joints 0.3 rad inside the limits) and seeds up to 0.3 rad
  // per joint away from them: the controller's waypoint steps are smaller.
  std::mt19937_64 rng(7);
  std::vector<Eigen::VectorXd> qs, seeds;
  for (int s = 0; s < o.poses; ++s) {
    Eigen::VectorXd q(kdl.joints()), seed(kdl.joints());
    for (int i = 0; i < kdl.joints(); ++i) {
      q[i] = std::uniform_real_distribution<double>(kdl.lower()[i] + 0.3, kdl.upper()[i] - 0.3)(rng);
      seed[i] = q[i] + std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
    }
    qs.push_back(q), seeds.push_back(seed);
  }
  std::vector<Eigen::Isometry3d> targets;
  for (const auto& q : qs) targets.push_back(kdl.forward(q));

  const int fk_rounds = 40;
  double sink = 0;
  auto t0 = Clock::now();
  for (int r = 0; r < fk_rounds; ++r)
    for (const auto& q : qs) sink += kdl.forward(q).translation().x();
  const double fk_kdl_us = 1000 * msSince(t0) / (fk_rounds * o.poses);
  t0 = Clock::now();
  for (int r = 0; r < fk_rounds; ++r)
    for (const auto& q : qs) sink += mj.forward(q).translation().x();
  const double fk_mj_us = 1000 * msSince(t0) / (fk_rounds * o.poses);

  std::vector<Eigen::VectorXd> sol_kdl, sol_mj;
  t0 = Clock::now();
  for (int s = 0; s < o.poses; ++s) sol_kdl.push_back(kdl.inverse(targets[s], seeds[s], ik));
  const double ik_kdl_us = 1000 * msSince(t0) / o.poses;
  t0 = Clock::now();
  for (int s = 0; s < o.poses; ++s) sol_mj.push_back(mj.inverse(targets[s], seeds[s]));
  const double ik_mj_us = 1000 * msSince(t0) / o.poses;

  double fk_m = 0, fk_rad = 0, dq_max = 0, ik_m = 0, ik_rad = 0;
  int reached = 0;
  for (int s = 0; s < o.poses; ++s) {
    const Eigen::Isometry3d a = kdl.forward(qs[s]), b = mj.forward(qs[s]);
    fk_m = std::max(fk_m, (a.translation() - b.translation()).norm()), fk_rad = std::max(fk_rad, angleBetween(a, b));
    dq_max = std::max(dq_max, (sol_kdl[s] - sol_mj[s]).cwiseAbs().maxCoeff());
    const Eigen::Isometry3d ka = kdl.forward(sol_kdl[s]), kb = kdl.forward(sol_mj[s]);
    ik_m = std::max(ik_m, (ka.translation() - kb.translation()).norm());
    ik_rad = std::max(ik_rad, angleBetween(ka, kb));
    reached += (ka.translation() - targets[s].translation()).norm() <= 0.002 && angleBetween(ka, targets[s]) <= 0.05;
  }
  if (o.json) {
    nlohmann::json j = {{"poses", o.poses},           {"fk_kdl_us", fk_kdl_us},
                        {"fk_mujoco_us", fk_mj_us},   {"ik_kdl_us", ik_kdl_us},
                        {"ik_mujoco_us", ik_mj_us},   {"fk_max_diff_m", fk_m},
                        {"fk_max_diff_rad", fk_rad},  {"ik_max_joint_diff_rad", dq_max},
                        {"ik_max_pose_diff_m", ik_m}, {"ik_max_pose_diff_rad", ik_rad},
                        {"ik_kdl_reached", reached}};
    printJson(j);
  } else {
    std::printf("nominal arm kinematics, %d random reachable poses, one thread (sink %.3g)\n", o.poses, sink);
    std::printf("  forward:  KDL (URDF) %7.2f us/call   MuJoCo (MJCF scratch data) %7.2f us/call\n", fk_kdl_us,
                fk_mj_us);
    std::printf(
        "  inverse:  KDL (URDF) %7.1f us/call   MuJoCo (MJCF scratch data) %7.1f us/call   (DLS + elbow preference)\n",
        ik_kdl_us, ik_mj_us);
    std::printf(
        "  agreement: FK %.2g m / %.2g rad; IK answers %.2g rad apart in joint space, %.2g m / %.2g rad in pose\n",
        fk_m, fk_rad, dq_max, ik_m, ik_rad);
    std::printf("  KDL IK within 2 mm and 0.05 rad: %d of %d\n", reached, o.poses);
  }
}

}  // namespace

const CommandRegistration kBenchKinematicsCommand{
    {"bench kinematics", "Nominal arm FK/IK per call: KDL on the URDF vs the MuJoCo path", kConfigDir | kJson,
     "print the figures as JSON"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<BenchKinematicsOptions>();
      cmd->add_option("--poses", o->poses, "random reachable poses")
          ->check(CLI::Range(1, 100000))
          ->capture_default_str();
      cmd->callback([o] { runBenchKinematics(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
