#include <mujoco/mujoco.h>

#include <cmath>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/mujoco_world.h"

namespace vsgrasp {

namespace {
const char* kJoints[kArmJoints] = {"j1_shoulder_yaw", "j2_shoulder_pitch", "j3_upper_arm_roll", "j4_elbow",
                                   "j5_forearm_roll", "j6_wrist_pitch", "j7_wrist_roll"};
const char* kActuators[kArmJoints] = {"j1", "j2", "j3", "j4", "j5", "j6", "j7"};

Eigen::Isometry3d sitePose(const mjModel* m, const mjData* d, int site) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = d->site_xmat[9 * site + 3 * r + c];
  T.translation() = Eigen::Vector3d(d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]);
  return T;
}
}  // namespace

void ArmErrorParams::validate() const {
  if (!(sigma_m >= 0 && drift_step_m >= 0 && drift_max_m >= 0)) throw Error("arm error: magnitudes must be >= 0");
}

ArmErrorParams parseArmErrorParams(const ConfigNode& s) {
  ArmErrorParams p;
  p.sigma_m = s.number("sigma_m", 0.0, 0.2);
  p.drift_step_m = s.number("drift_step_m", 0.0, 0.1);
  p.drift_max_m = s.number("drift_max_m", 0.0, 0.2);
  p.seed = std::uint64_t(s.integer("seed", 0, 2147483647));
  s.rejectUnknownKeys();
  return p;
}

SimArm::SimArm(MujocoWorld& world, const ArmErrorParams& error) : world_(world), p_(error), rng_(error.seed) {
  p_.validate();
  site_ = world_.siteId("gripper_basis");
  for (int i = 0; i < kArmJoints; ++i) {
    qadr_[i] = world_.model()->jnt_qposadr[world_.jointId(kJoints[i])];
    dof_[i] = world_.model()->jnt_dofadr[world_.jointId(kJoints[i])];
    act_[i] = world_.actuatorId(kActuators[i]);
  }
  finger_act_[0] = world_.actuatorId("finger_left");
  finger_act_[1] = world_.actuatorId("finger_right");
  for (int i = 0; i < kArmJoints; ++i) state_.commanded[i] = world_.data()->qpos[qadr_[i]];
  state_.commanded_pose = forward(state_.commanded);
}

Eigen::Isometry3d SimArm::forward(const ArmJoints& q) const {
  const mjModel* m = world_.model();
  mjData* d = mj_makeData(m);
  mju_copy(d->qpos, world_.data()->qpos, m->nq);
  for (int i = 0; i < kArmJoints; ++i) d->qpos[qadr_[i]] = q[i];
  mj_kinematics(m, d);
  const Eigen::Isometry3d T = sitePose(m, d, site_);
  mj_deleteData(d);
  return T;
}

ArmJoints SimArm::inverse(const Eigen::Isometry3d& target, const ArmJoints& seed) const {
  // Damped least squares can stall in a local minimum: retry from a ready pose.
  try {
    return inverseFrom(target, seed);
  } catch (const Error&) {
    return inverseFrom(target, ArmJoints{0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0});
  }
}

ArmJoints SimArm::inverseFrom(const Eigen::Isometry3d& target, const ArmJoints& seed) const {
  const mjModel* m = world_.model();
  mjData* d = mj_makeData(m);
  mju_copy(d->qpos, world_.data()->qpos, m->nq);
  ArmJoints q = seed;
  std::vector<mjtNum> jacp(3 * m->nv), jacr(3 * m->nv);
  double pos_err = 1e9, rot_err = 1e9;
  for (int it = 0; it < 200; ++it) {
    for (int i = 0; i < kArmJoints; ++i) d->qpos[qadr_[i]] = q[i];
    mj_kinematics(m, d);
    mj_comPos(m, d);
    const Eigen::Isometry3d T = sitePose(m, d, site_);
    const Eigen::Vector3d ep = target.translation() - T.translation();
    const Eigen::AngleAxisd aa(target.linear() * T.linear().transpose());
    const Eigen::Vector3d er = aa.angle() * aa.axis();
    pos_err = ep.norm(), rot_err = er.norm();
    if (pos_err < 2e-4 && rot_err < 2e-3) break;
    mj_jacSite(m, d, jacp.data(), jacr.data(), site_);
    Eigen::Matrix<double, 6, kArmJoints> J;
    for (int i = 0; i < kArmJoints; ++i) {
      for (int r = 0; r < 3; ++r) J(r, i) = jacp[r * m->nv + dof_[i]], J(r + 3, i) = jacr[r * m->nv + dof_[i]];
    }
    Eigen::Matrix<double, 6, 1> e;
    e << ep, 0.5 * er;
    const double lambda = 0.05;
    const Eigen::Matrix<double, kArmJoints, 1> dq =
        J.transpose() * (J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(e);
    for (int i = 0; i < kArmJoints; ++i) {
      const int j = world_.jointId(kJoints[i]);
      q[i] = std::clamp(q[i] + std::clamp(dq(i), -0.2, 0.2), double(m->jnt_range[2 * j]), double(m->jnt_range[2 * j + 1]));
    }
  }
  mj_deleteData(d);
  if (pos_err > 0.002 || rot_err > 0.05)
    throw Error("arm: pose out of reach (" + std::to_string(1000 * pos_err) + " mm, " + std::to_string(rot_err) +
                " rad from the target)");
  return q;
}

void SimArm::commandJoints(const ArmJoints& q) {
  state_.commanded = q;
  state_.commanded_pose = forward(q);
  for (int i = 0; i < kArmJoints; ++i) world_.data()->ctrl[act_[i]] = q[i];
  state_.moving = true;
}

void SimArm::commandPose(const Eigen::Isometry3d& T) {
  // The real arm misses: fresh error per move plus drift; the model does not know.
  std::normal_distribution<double> g(0.0, 1.0);
  drift_ += p_.drift_step_m * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  if (drift_.norm() > p_.drift_max_m) drift_ *= p_.drift_max_m / drift_.norm();
  last_error_ = drift_ + p_.sigma_m * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  Eigen::Isometry3d reached = T;
  reached.translation() += last_error_;
  const ArmJoints q = inverse(reached, state_.commanded);
  inverse(T, state_.commanded);  // the nominal target must be reachable too
  for (int i = 0; i < kArmJoints; ++i) world_.data()->ctrl[act_[i]] = q[i];
  state_.commanded = q;
  state_.commanded_pose = T;
  state_.moving = true;
}

void SimArm::commandGripper(double opening_m) {
  // Each finger slides (0.11 - opening) / 2 inwards from fully open.
  const double travel = std::clamp((0.11 - opening_m) / 2, 0.0, 0.055);
  world_.data()->ctrl[finger_act_[0]] = travel;
  world_.data()->ctrl[finger_act_[1]] = travel;
  state_.gripper_width_m = opening_m;
}

void SimArm::stop() {
  for (int i = 0; i < kArmJoints; ++i) world_.data()->ctrl[act_[i]] = world_.data()->qpos[qadr_[i]];
  state_.moving = false;
}

ArmState SimArm::state() const {
  ArmState s = state_;
  double speed = 0;
  for (int i = 0; i < kArmJoints; ++i) {
    s.measured[i] = world_.data()->qpos[qadr_[i]];
    speed = std::max(speed, std::abs(world_.data()->qvel[dof_[i]]));
  }
  s.moving = speed > 0.01;
  return s;
}

Eigen::Isometry3d SimArm::truePose() const { return sitePose(world_.model(), world_.data(), site_); }

SimPanTilt::SimPanTilt(MujocoWorld& w) : world_(w) {
  const mjModel* m = w.model();
  const int pj = w.jointId("pan"), tj = w.jointId("tilt");
  pan_q_ = m->jnt_qposadr[pj], tilt_q_ = m->jnt_qposadr[tj];
  lo_ = {m->jnt_range[2 * pj], m->jnt_range[2 * tj]};
  hi_ = {m->jnt_range[2 * pj + 1], m->jnt_range[2 * tj + 1]};
  pan_act_ = w.actuatorId("pan"), tilt_act_ = w.actuatorId("tilt");
  cmd_ = measured();
}

void SimPanTilt::command(double pan, double tilt) {
  cmd_ = {std::clamp(pan, lo_.x(), hi_.x()), std::clamp(tilt, lo_.y(), hi_.y())};
  world_.data()->ctrl[pan_act_] = cmd_.x();
  world_.data()->ctrl[tilt_act_] = cmd_.y();
}

Eigen::Vector2d SimPanTilt::measured() const { return {world_.data()->qpos[pan_q_], world_.data()->qpos[tilt_q_]}; }

}  // namespace vsgrasp
