#include <mujoco/mujoco.h>

#include <cmath>
#include <filesystem>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/sim/mujoco_world.h"
#include "vsgrasp/sim/scene_models.h"
#include "vsgrasp/sim/sim_arm.h"

#include "vsgrasp/sim/sim_clock.h"

namespace vsgrasp {

const std::array<const char*, kArmJoints> kArmJointNames = {"j1_shoulder_yaw", "j2_shoulder_pitch", "j3_upper_arm_roll",
                                                            "j4_elbow",        "j5_forearm_roll",   "j6_wrist_pitch",
                                                            "j7_wrist_roll"};
const std::array<const char*, kArmJoints> kArmActuatorNames = {"j1", "j2", "j3", "j4", "j5", "j6", "j7"};
ArmJoints toArmJoints(const JointVector& q, const std::string& who) {
  if (q.size() != std::size_t(kArmJoints))
    throw Error(who + ": " + std::to_string(q.size()) + " joint angles given, the arm has " +
                std::to_string(kArmJoints));
  ArmJoints a;
  std::copy(q.begin(), q.end(), a.begin());
  return a;
}
JointVector toJointVector(const ArmJoints& q) { return JointVector(q.begin(), q.end()); }

namespace {
const auto& kJoints = kArmJointNames;
const auto& kActuators = kArmActuatorNames;

// The chain from the base to the gripper basis G (configs/robot/arm.urdf: the MJCF's site).
ArmKinematics nominalKinematics(const std::string& urdf_path) {
  try {
    return ArmKinematics::fromUrdf(urdf_path, "arm_base", "gripper_basis");
  } catch (const Error& e) {
    throw Error(std::string("sim arm (sim.yaml arm.urdf): ") + e.what());
  }
}

Eigen::Isometry3d sitePose(const mjModel* m, const mjData* d, int site) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = d->site_xmat[9 * site + 3 * r + c];
  T.translation() = Eigen::Vector3d(d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]);
  return T;
}

// The rotation of a rotation vector (axis times angle, rad); the identity for zero.
Eigen::Matrix3d rotationOf(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  return angle > 0 ? Eigen::AngleAxisd(angle, v / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
}
}  // namespace

void ArmErrorParams::validate() const {
  if (!(sigma_m >= 0 && drift_step_m >= 0 && drift_max_m >= 0)) throw Error("arm error: magnitudes must be >= 0");
  if (!(correlation_length_m > 0)) throw Error("arm error: correlation_length_m must be > 0");
  if (!(max_error_m >= 0)) throw Error("arm error: max_error_m must be >= 0");
  if (!(orientation_error_deg >= 0 && orientation_error_deg <= 30))
    throw Error("arm error: orientation_error_deg must be in [0, 30]");
}

ArmErrorParams parseArmErrorParams(const ConfigNode& s) {
  ArmErrorParams p;
  p.sigma_m = s.number("sigma_m", 0.0, 0.2);
  p.drift_step_m = s.number("drift_step_m", 0.0, 0.1);
  p.drift_max_m = s.number("drift_max_m", 0.0, 0.2);
  p.correlation_length_m = s.number("correlation_length_m", 0.001, 10.0);
  p.max_error_m = s.number("max_error_m", 0.0, 1.0);
  p.orientation_error_deg = s.number("orientation_error_deg", 0.0, 30.0);
  p.seed = std::uint64_t(s.integer("seed", 0, 2147483647));
  s.rejectUnknownKeys();
  return p;
}

void ArmMotionParams::validate() const {
  if (!(max_joint_speed_rad_s > 0)) throw Error("arm motion: max_joint_speed_rad_s must be > 0");
  if (!(joint_limit_gain >= 0 && joint_limit_margin_rad > 0))
    throw Error("arm motion: joint_limit_gain must be >= 0 and joint_limit_margin_rad > 0");
  if (urdf_path.empty()) throw Error("arm motion: urdf_path (sim.yaml arm.urdf) is not set");
  if (!(gripper.max_opening_m > 0)) throw Error("arm motion: the gripper (robot.yaml gripper) is not set");
}

ArmMotionParams parseArmMotionParams(const ConfigNode& s) {
  ArmMotionParams p;
  p.max_joint_speed_rad_s = s.number("max_joint_speed_rad_s", 0.01, 10.0);
  p.gravity_compensation = s.flag("gravity_compensation");
  p.elbow_preference_gain = s.number("elbow_preference_gain", 0.0, 0.5);
  const auto away = s.numbers("elbow_away", 3, 3, -1.0, 1.0);
  p.elbow_away = Eigen::Vector3d(away[0], away[1], away[2]);
  if (p.elbow_preference_gain > 0 && p.elbow_away.norm() < 1e-6)
    s.fail("elbow_away", "must not be zero while elbow_preference_gain > 0");
  p.blend_distance_m = s.number("blend_distance_m", 0.0, 0.2);
  p.joint_limit_gain = s.number("joint_limit_gain", 0.0, 0.5);
  p.joint_limit_margin_rad = s.number("joint_limit_margin_rad", 0.01, 1.0);
  p.urdf_path = (std::filesystem::path(s.file()).parent_path() / s.text("urdf")).string();  // read by SimArm
  s.rejectUnknownKeys();
  return p;
}

SimArm::SimArm(MujocoWorld& world, const ArmErrorParams& error, const ArmMotionParams& motion)
    : world_(world),
      p_(error),
      motion_((motion.validate(), motion)),
      nominal_(nominalKinematics(motion.urdf_path)),
      rng_(error.seed) {
  p_.validate();
  refuseSceneMismatches(world_.path(), "robot.yaml gripper", sceneGripperMismatches(world_, motion_.gripper));
  site_ = world_.siteId("gripper_basis");
  if (nominal_.joints() != kArmJoints)
    throw Error("sim arm: " + motion_.urdf_path + " has " + std::to_string(nominal_.joints()) +
                " joints from arm_base to gripper_basis, the MJCF arm " + std::to_string(kArmJoints));
  for (int i = 0; i < kArmJoints; ++i)
    if (nominal_.jointNames()[i] != kJoints[i])
      throw Error("sim arm: joint " + std::to_string(i + 1) + " of " + motion_.urdf_path + " is '" +
                  nominal_.jointNames()[i] + "', the MJCF's '" + kJoints[i] + "'");
  // Redundancy: move the elbow along elbow_away (away from the camera mast: a raised elbow
  // on the camera's side put the forearm across its view of the fingers) in the task's null
  // space, so the gripper pose is unaffected.
  ik_.elbow_gain = motion_.elbow_preference_gain;
  ik_.elbow_link = "forearm";  // the elbow joint's link
  ik_.elbow_away = motion_.elbow_away;
  // Off its limits: a joint clamped there stalls the least squares short of reachable poses
  // (the forearm roll and wrist roll wound onto their limits on streamed corrections).
  ik_.limit_gain = motion_.joint_limit_gain;
  ik_.limit_margin_rad = motion_.joint_limit_margin_rad;
  for (int i = 0; i < kArmJoints; ++i) {
    qadr_[i] = world_.model()->jnt_qposadr[world_.jointId(kJoints[i])];
    dof_[i] = world_.model()->jnt_dofadr[world_.jointId(kJoints[i])];
    act_[i] = world_.actuatorId(kActuators[i]);
  }
  finger_act_[0] = world_.actuatorId("finger_left");
  finger_act_[1] = world_.actuatorId("finger_right");
  for (int i = 0; i < kArmJoints; ++i) commanded_[i] = world_.data()->qpos[qadr_[i]];
  target_ = setpoint_ = commanded_;
  state_.commanded_pose = forward(commanded_);
  hook_ = world_.addPreStep([this] { preStep(); });
}

SimArm::~SimArm() { world_.removePreStep(hook_); }

void SimArm::preStep() {
  const mjModel* m = world_.model();
  mjData* d = world_.data();
  const double max_step = motion_.max_joint_speed_rad_s * m->opt.timestep;
  // Follow the waypoints; all joints arrive at each one together.
  const ArmJoints& goal = next_waypoint_ < path_.size() ? path_[next_waypoint_] : target_;
  double longest = 0;
  for (int i = 0; i < kArmJoints; ++i) longest = std::max(longest, std::abs(goal[i] - setpoint_[i]));
  const double scale = longest > max_step ? max_step / longest : 1.0;
  if (scale == 1.0 && next_waypoint_ < path_.size()) ++next_waypoint_;
  for (int i = 0; i < kArmJoints; ++i) {
    setpoint_[i] += scale * (goal[i] - setpoint_[i]);
    d->ctrl[act_[i]] = setpoint_[i];
    // qfrc_bias is from the previous step: one 2 ms step of lag is negligible.
    d->qfrc_applied[dof_[i]] = motion_.gravity_compensation ? d->qfrc_bias[dof_[i]] : 0.0;
  }
}

void SimArm::reset(const ArmJoints& q) {
  home_ = q;
  mjData* d = world_.data();
  for (int i = 0; i < kArmJoints; ++i) {
    d->qpos[qadr_[i]] = q[i];
    d->qvel[dof_[i]] = 0;
    d->ctrl[act_[i]] = q[i];
  }
  target_ = setpoint_ = commanded_ = q;
  path_.clear();
  line_.clear();
  state_.commanded_pose = forward(q);
  state_.fault.clear();
  commandGripper(motion_.gripper.max_opening_m);
  mj_forward(world_.model(), d);
}

namespace {
Eigen::VectorXd toVector(const ArmJoints& q) {
  return Eigen::Map<const Eigen::VectorXd>(q.data(), Eigen::Index(q.size()));
}
}  // namespace

Eigen::Isometry3d SimArm::forward(const ArmJoints& q) const { return nominal_.forward(toVector(q)); }

ArmJoints SimArm::inverse(const Eigen::Isometry3d& target, const ArmJoints& seed) const {
  // Damped least squares can stall in a local minimum or on a joint limit:
  // retry from the reset pose and from a ready pose before giving up.
  const ArmJoints restarts[] = {seed, home_, ArmJoints{0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0}};
  for (std::size_t i = 0;; ++i) {
    try {
      return inverseFrom(target, restarts[i]);
    } catch (const OutOfReach&) {
      if (i + 1 == std::size(restarts)) throw;
    }
  }
}

ArmJoints SimArm::inverseFrom(const Eigen::Isometry3d& target, const ArmJoints& seed, bool strict) const {
  IkOptions o = ik_;
  o.strict = strict;
  const Eigen::VectorXd q = nominal_.inverse(target, toVector(seed), o);
  ArmJoints out;
  std::copy(q.data(), q.data() + q.size(), out.begin());
  return out;
}

void SimArm::commandJoints(const JointVector& joints) {
  SimClock::Call call(clock_);
  const ArmJoints q = toArmJoints(joints, name());
  commanded_ = target_ = q;
  state_.commanded_pose = forward(q);
  state_.moving = true;
}

void SimArm::commandPose(const Eigen::Isometry3d& T) {
  SimClock::Call call(clock_);
  // The real arm misses: fresh error per move plus drift; the model does not know.
  std::normal_distribution<double> g(0.0, 1.0);
  const double move_m = (T.translation() - state_.commanded_pose.translation()).norm();
  const double rho = first_move_ ? 0.0 : std::exp(-std::pow(move_m / p_.correlation_length_m, 2));
  const double renew = std::sqrt(1 - rho * rho);
  Eigen::Vector3d drift = drift_ + renew * p_.drift_step_m * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  if (drift.norm() > p_.drift_max_m) drift *= p_.drift_max_m / drift.norm();
  const Eigen::Vector3d fresh = rho * fresh_ + renew * p_.sigma_m * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  Eigen::Vector3d error = drift + fresh;
  // The orientation part: a turn of the gripper basis, renewed as the fresh error is. Drawn
  // only when the world has one, so worlds without it keep their draws.
  Eigen::Vector3d turn = turn_;
  if (p_.orientation_error_deg > 0)
    turn = rho * turn_ + renew * p_.orientation_error_deg * M_PI / 180 * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  const auto turned = [&](const Eigen::Isometry3d& pose) {
    Eigen::Isometry3d out = pose;
    out.linear() = rotationOf(turn) * pose.linear();
    return out;
  };
  // A bounded arm (the paper's epsilon is "the maximal error"): no move misses by more.
  if (p_.max_error_m > 0 && error.norm() > p_.max_error_m) error *= p_.max_error_m / error.norm();
  inverse(T, setpoint_);  // the nominal target must be reachable: only that refuses a request
  // The error is the arm's, not a smaller workspace: where the erroneous goal lies out of
  // reach, the arm misses by less (the error shrunk until the goal is reachable).
  for (const double shrink : {1.0, 0.5, 0.25, 0.0}) {
    Eigen::Isometry3d goal = turned(T);
    goal.translation() += shrink * error;
    try {
      if (shrink > 0) inverse(goal, setpoint_);
      error *= shrink;
      break;
    } catch (const OutOfReach&) {
    }
  }
  Eigen::Isometry3d to = turned(T);
  to.translation() += error;
  if (!blend(to)) planLine(to);
  drift_ = drift;
  fresh_ = fresh;
  turn_ = last_turn_ = turn;
  first_move_ = false;
  last_error_ = error;
  commanded_ = target_ = path_.back();
  state_.commanded_pose = T;
  state_.moving = true;
}

// A straight line (1 cm, 0.05 rad steps) from where the arm's servo set-point is now to
// `to`, so the arm does not sweep through the scene between distant poses. From the
// set-point, not from the last goal: a request that arrives mid-move far off the running
// move would otherwise send the set-point from here straight, in joint space, to the end
// of the new line. At rest the two are the same.
void SimArm::planLine(const Eigen::Isometry3d& to) {
  const Eigen::Isometry3d from = forward(setpoint_);
  const Eigen::Quaterniond q0(from.linear()), q1(to.linear());
  const double dist = (to.translation() - from.translation()).norm(), turn = q0.angularDistance(q1);
  const int steps = std::max(1, int(std::ceil(std::max(dist / 0.01, turn / 0.05))));
  std::vector<ArmJoints> path;
  std::vector<Eigen::Isometry3d> line;
  ArmJoints q = setpoint_;
  for (int k = 1; k <= steps; ++k) {
    const double s = double(k) / steps;
    Eigen::Isometry3d W = Eigen::Isometry3d::Identity();
    W.linear() = q0.slerp(s, q1).toRotationMatrix();
    W.translation() = (1 - s) * from.translation() + s * to.translation();
    q = k < steps ? inverseFrom(W, q, false) : inverse(W, q);  // waypoints: best effort
    path.push_back(q);
    line.push_back(W);
  }
  path_ = std::move(path);
  line_ = std::move(line);
  next_waypoint_ = 0;
}

// A request that arrives mid-move a little off the running move's goal (the paper's
// correction while moving) bends the rest of that move: each waypoint still ahead is
// shifted by its share of the goal's change and re-solved from its old joints, so the
// arm keeps its course and its IK branch. Replanned from the set-point instead, every
// frame's request started a new line whose last waypoint the arm never reached (a move
// that changes branch swings in joint space for seconds).
bool SimArm::blend(const Eigen::Isometry3d& to) {
  const bool running = !path_.empty() && (next_waypoint_ < path_.size() || setpoint_ != target_);
  if (!running) return false;
  const Eigen::Vector3d shift = to.translation() - line_.back().translation();
  const double turn = Eigen::Quaterniond(to.linear()).angularDistance(Eigen::Quaterniond(line_.back().linear()));
  if (shift.norm() > motion_.blend_distance_m || turn > 0.05) return false;
  const std::size_t first = std::min(next_waypoint_, path_.size() - 1), n = path_.size() - first;
  std::vector<ArmJoints> path = path_;
  std::vector<Eigen::Isometry3d> line = line_;
  try {
    for (std::size_t k = first; k < path.size(); ++k) {
      const double s = double(k - first + 1) / double(n);
      line[k].translation() += s * shift;
      if (k + 1 == path.size()) line[k].linear() = to.linear();
      path[k] = k + 1 < path.size() ? inverseFrom(line[k], path_[k], false) : inverseFrom(line[k], path_[k]);
    }
  } catch (const OutOfReach&) {
    return false;  // not from the old branch: a new line
  }
  path_ = std::move(path);
  line_ = std::move(line);
  return true;
}

void SimArm::commandGripper(double opening_m) {
  SimClock::Call call(clock_);
  // Each finger slides (max opening - opening) / 2 inwards from fully open.
  const double open = motion_.gripper.max_opening_m;
  const double travel = std::clamp((open - opening_m) / 2, 0.0, open / 2);
  world_.data()->ctrl[finger_act_[0]] = travel;
  world_.data()->ctrl[finger_act_[1]] = travel;
  state_.gripper_width_m = opening_m;
}

void SimArm::stop() {
  SimClock::Call call(clock_);
  for (int i = 0; i < kArmJoints; ++i) target_[i] = setpoint_[i] = world_.data()->qpos[qadr_[i]];
  path_.clear();
  line_.clear();
  commanded_ = target_;
  state_.moving = false;
}

ArmState SimArm::state() const {
  SimClock::Call call(clock_);
  ArmState s = state_;
  s.stamp_s = world_.time();
  s.commanded = toJointVector(commanded_);
  ArmJoints measured;
  double speed = 0;
  for (int i = 0; i < kArmJoints; ++i) {
    measured[i] = world_.data()->qpos[qadr_[i]];
    speed = std::max(speed, std::abs(world_.data()->qvel[dof_[i]]));
  }
  bool settling = false;
  for (int i = 0; i < kArmJoints; ++i) settling = settling || std::abs(target_[i] - setpoint_[i]) > 1e-9;
  s.moving = settling || speed > 0.01;
  // The controller cannot see its own error: it believes it is where it was told to go.
  s.measured = toJointVector(measured);
  s.estimated_pose = forward(measured);
  s.estimated_pose.translation() -= last_error_;
  s.estimated_pose.linear() = rotationOf(last_turn_).transpose() * s.estimated_pose.linear();
  return s;
}

Eigen::Isometry3d SimArm::truePose() const { return sitePose(world_.model(), world_.data(), site_); }

SimPanTilt::SimPanTilt(MujocoWorld& w, double max_speed_rad_s) : world_(w), speed_(max_speed_rad_s) {
  if (!(speed_ > 0)) throw Error("pan-tilt: max_speed_rad_s must be > 0");
  const mjModel* m = w.model();
  const int pj = w.jointId("pan"), tj = w.jointId("tilt");
  pan_q_ = m->jnt_qposadr[pj], tilt_q_ = m->jnt_qposadr[tj];
  lo_ = {m->jnt_range[2 * pj], m->jnt_range[2 * tj]};
  hi_ = {m->jnt_range[2 * pj + 1], m->jnt_range[2 * tj + 1]};
  pan_act_ = w.actuatorId("pan"), tilt_act_ = w.actuatorId("tilt");
  cmd_ = setpoint_ = state().measured;
  hook_ = w.addPreStep([this] {
    const double step = speed_ * world_.model()->opt.timestep;
    for (int i = 0; i < 2; ++i) setpoint_[i] += std::clamp(cmd_[i] - setpoint_[i], -step, step);
    world_.data()->ctrl[pan_act_] = setpoint_.x();
    world_.data()->ctrl[tilt_act_] = setpoint_.y();
  });
}

SimPanTilt::~SimPanTilt() { world_.removePreStep(hook_); }

void SimPanTilt::command(double pan, double tilt) {
  SimClock::Call call(clock_);
  cmd_ = {std::clamp(pan, lo_.x(), hi_.x()), std::clamp(tilt, lo_.y(), hi_.y())};
}

void SimPanTilt::stop() {
  SimClock::Call call(clock_);
  cmd_ = setpoint_ = state().measured;
}

PanTiltState SimPanTilt::state() const {
  SimClock::Call call(clock_);
  PanTiltState s;
  s.stamp_s = world_.time();
  s.commanded = cmd_;
  s.measured = {world_.data()->qpos[pan_q_], world_.data()->qpos[tilt_q_]};
  return s;
}

}  // namespace vsgrasp
