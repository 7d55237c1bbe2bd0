// `vsgrasp bench kinematics`: time per call of the controller's nominal forward
// and inverse kinematics, ArmKinematics (configs/robot/arm.urdf, Orocos KDL)
// against the MuJoCo path SimArm used before (mj_kinematics / mj_jacSite on a
// scratch mjData of the MJCF), and how far the two IK answers are apart. The
// MuJoCo path here is the peer, as PCL is in `bench segment`.
#include <mujoco/mujoco.h>
#include <nlohmann/json.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <random>

#include "commands.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/drivers/arm_kinematics.h"
#include "vsgrasp/sim/mujoco_world.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_config.h"

namespace vsgrasp::cli {

namespace {

// The nominal kinematics SimArm computed with MuJoCo until the URDF model replaced it.
class MujocoKinematics {
 public:
  MujocoKinematics(MujocoWorld& w, const ArmMotionParams& motion)
      : m_(w.model()), d_(mj_makeData(w.model())), motion_(motion), site_(w.siteId("gripper_basis")),
        elbow_(w.bodyId("forearm")), jacp_(3 * m_->nv), jacr_(3 * m_->nv) {
    for (int i = 0; i < kArmJoints; ++i) {
      const int j = w.jointId(kArmJointNames[i]);
      qadr_[i] = m_->jnt_qposadr[j], dof_[i] = m_->jnt_dofadr[j];
      lo_[i] = m_->jnt_range[2 * j], hi_[i] = m_->jnt_range[2 * j + 1];
    }
  }
  ~MujocoKinematics() { mj_deleteData(d_); }
  MujocoKinematics(const MujocoKinematics&) = delete;
  MujocoKinematics& operator=(const MujocoKinematics&) = delete;

  Eigen::Isometry3d forward(const Eigen::VectorXd& q) {
    for (int i = 0; i < kArmJoints; ++i) d_->qpos[qadr_[i]] = q[i];
    mj_kinematics(m_, d_);
    return site();
  }

  Eigen::VectorXd inverse(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed) {
    Eigen::VectorXd q = seed;
    for (int it = 0; it < 200; ++it) {
      for (int i = 0; i < kArmJoints; ++i) d_->qpos[qadr_[i]] = q[i];
      mj_kinematics(m_, d_);
      mj_comPos(m_, d_);
      const Eigen::Isometry3d T = site();
      const Eigen::Vector3d ep = target.translation() - T.translation();
      const Eigen::AngleAxisd aa(target.linear() * T.linear().transpose());
      const Eigen::Vector3d er = aa.angle() * aa.axis();
      if (ep.norm() < 2e-4 && er.norm() < 2e-3) break;
      mj_jacSite(m_, d_, jacp_.data(), jacr_.data(), site_);
      Eigen::Matrix<double, 6, kArmJoints> J;
      for (int i = 0; i < kArmJoints; ++i)
        for (int r = 0; r < 3; ++r) J(r, i) = jacp_[r * m_->nv + dof_[i]], J(r + 3, i) = jacr_[r * m_->nv + dof_[i]];
      Eigen::Matrix<double, 6, 1> e;
      e << ep, 0.5 * er;
      const Eigen::Matrix<double, 6, 6> JJt = J * J.transpose() + 0.05 * 0.05 * Eigen::Matrix<double, 6, 6>::Identity();
      Eigen::Matrix<double, kArmJoints, 1> dq = J.transpose() * JJt.ldlt().solve(e);
      if (motion_.elbow_preference_gain > 0) {
        mj_jacBody(m_, d_, jacp_.data(), nullptr, elbow_);
        const Eigen::Vector3d away = motion_.elbow_away.normalized();
        Eigen::Matrix<double, kArmJoints, 1> grad;
        for (int i = 0; i < kArmJoints; ++i)
          grad(i) = away.x() * jacp_[dof_[i]] + away.y() * jacp_[m_->nv + dof_[i]] + away.z() * jacp_[2 * m_->nv + dof_[i]];
        const Eigen::Matrix<double, kArmJoints, kArmJoints> N =
            Eigen::Matrix<double, kArmJoints, kArmJoints>::Identity() - J.transpose() * JJt.ldlt().solve(J);
        dq += N * (motion_.elbow_preference_gain * grad);
      }
      for (int i = 0; i < kArmJoints; ++i) q[i] = std::clamp(q[i] + std::clamp(dq(i), -0.2, 0.2), lo_[i], hi_[i]);
    }
    return q;
  }

 private:
  Eigen::Isometry3d site() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) T.linear()(r, c) = d_->site_xmat[9 * site_ + 3 * r + c];
    T.translation() = Eigen::Map<const Eigen::Vector3d>(d_->site_xpos + 3 * site_);
    return T;
  }
  const mjModel* m_;
  mjData* d_;
  ArmMotionParams motion_;
  int site_, elbow_, qadr_[kArmJoints], dof_[kArmJoints];
  double lo_[kArmJoints], hi_[kArmJoints];
  std::vector<mjtNum> jacp_, jacr_;
};

struct BenchKinematicsOptions {
  std::string config_dir = defaultConfigDir();
  int poses = 500;
  bool json = false;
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
    nlohmann::json j = {{"poses", o.poses},           {"fk_kdl_us", fk_kdl_us},   {"fk_mujoco_us", fk_mj_us},
                        {"ik_kdl_us", ik_kdl_us},     {"ik_mujoco_us", ik_mj_us}, {"fk_max_diff_m", fk_m},
                        {"fk_max_diff_rad", fk_rad},  {"ik_max_joint_diff_rad", dq_max},
                        {"ik_max_pose_diff_m", ik_m}, {"ik_max_pose_diff_rad", ik_rad}, {"ik_kdl_reached", reached}};
    std::cout << j.dump() << "\n";
  } else {
    std::printf("nominal arm kinematics, %d random reachable poses, one thread (sink %.3g)\n", o.poses, sink);
    std::printf("  forward:  KDL (URDF) %7.2f us/call   MuJoCo (MJCF scratch data) %7.2f us/call\n", fk_kdl_us, fk_mj_us);
    std::printf("  inverse:  KDL (URDF) %7.1f us/call   MuJoCo (MJCF scratch data) %7.1f us/call   (DLS + elbow preference)\n",
                ik_kdl_us, ik_mj_us);
    std::printf("  agreement: FK %.2g m / %.2g rad; IK answers %.2g rad apart in joint space, %.2g m / %.2g rad in pose\n",
                fk_m, fk_rad, dq_max, ik_m, ik_rad);
    std::printf("  KDL IK within 2 mm and 0.05 rad: %d of %d\n", reached, o.poses);
  }
}

}  // namespace

void addBenchKinematicsCommand(CLI::App& bench) {
  auto* cmd = bench.add_subcommand("kinematics", "Nominal arm FK/IK per call: KDL on the URDF vs the MuJoCo path");
  auto o = std::make_shared<BenchKinematicsOptions>();
  cmd->add_option("--poses", o->poses, "random reachable poses")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--config-dir", o->config_dir, "folder of the YAML configs")->capture_default_str();
  cmd->add_flag("--json", o->json, "print the figures as JSON");
  cmd->callback([o] { runBenchKinematics(*o); });
}

}  // namespace vsgrasp::cli
