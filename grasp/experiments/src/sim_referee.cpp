#include "vsgrasp/experiments/sim_referee.h"

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/sim/mujoco_world.h"
#include "vsgrasp/sim/sim_cell.h"

namespace vsgrasp {

SimReferee::SimReferee(SimCell& cell, const std::string& object, const JudgeParams& judge)
    : cell_(cell),
      judge_(judge),
      body_(cell.world().bodyId(object)),
      left_(cell.world().bodyId("finger_left")),
      right_(cell.world().bodyId("finger_right")),
      hand_(cell.world().bodyId("hand")),
      arm_root_(cell.world().bodyId("arm_base")) {
  judge_.start(observe());
  hook_ = cell_.world().addPreStep([this] { judge_.observe(observe()); });
}

SimReferee::~SimReferee() { cell_.world().removePreStep(hook_); }

Eigen::Vector3d SimReferee::objectPosition() const { return cell_.world().bodyPosition(body_); }

void SimReferee::onFrame() { judge_.observe(observe()); }

JudgeObservation SimReferee::observe() const {
  const MujocoWorld& w = cell_.world();
  JudgeObservation o;
  o.t_s = w.time();
  o.object_position = objectPosition();
  o.object_orientation = w.bodyOrientation(body_);
  const auto in_gripper = [&](int b) {
    for (; b > 0; b = w.bodyParent(b))
      if (b == hand_) return true;
    return false;
  };
  for (const int other : w.bodiesTouching(body_)) {
    if (w.bodyRoot(other) != arm_root_) continue;
    const bool gripper = in_gripper(other);
    o.gripper_contact = o.gripper_contact || gripper;
    o.arm_contact = o.arm_contact || !gripper;
    o.left_finger_contact = o.left_finger_contact || other == left_;
    o.right_finger_contact = o.right_finger_contact || other == right_;
    if (o.toucher.empty() || gripper) o.toucher = w.bodyName(other);
  }
  return o;
}

JudgeParams loadWorldJudge(const std::string& config_dir, const std::string& world) {
  const ConfigNode w = ConfigNode::loadFile(worldFile(config_dir, world));
  return parseJudgeParams(w.child("judge"));
}

}  // namespace vsgrasp
