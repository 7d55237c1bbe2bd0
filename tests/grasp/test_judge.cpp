// The judge's rules on hand-made histories of the object's pose and contacts,
// played through the task's sequencer as the task does: each of the paper's six
// outcomes, and where the paper world and the harsh world differ.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <memory>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/grasp/blocks/grasp_sequencer.h"
#include "vsgrasp/grasp/grasp_judge.h"

using namespace vsgrasp;

namespace {

JudgeParams paperJudge() {
  return JudgeParams{JudgeParams::Toucher::Gripper, false, 0.35, 0.06, JudgeParams::LiftSuccess::Held, 0.01};
}
JudgeParams harshJudge() {
  return JudgeParams{JudgeParams::Toucher::Arm, true, 0.35, 0.06, JudgeParams::LiftSuccess::Risen, 0.01};
}

SequencerParams taskConfig() {
  SequencerParams c;
  c.detection_timeout_s = 30, c.arrival_timeout_s = 30;
  c.close_time_s = 1;
  c.lift_height_m = 0.15, c.lift_hold_s = 1, c.lift_motion_timeout_s = 20;
  return c;
}

constexpr double kSuccessHeight = 0.10;  // grasp.yaml lift.success_height_m

const Eigen::Vector3d kRest(0.60, 0.0, -0.05);

// What happens in the scene, as a function of the time and the task's phase.
struct History {
  bool detected = true, arrives = true;  // the task reaches the approach / the close
  double detect_at_s = 2, close_at_s = 8;
  std::function<void(double t, Phase p, JudgeObservation& o)> scene;  // changes to the resting, untouched object
};

// Plays a history through the judge and the sequencer at 30 Hz, as GraspTask does.
Outcome play(const JudgeParams& jp, const History& h) {
  const SequencerParams c = taskConfig();
  GraspSequencer seq(c);
  GraspJudge judge(jp);
  const auto observed = [&](double t) {
    JudgeObservation o;
    o.t_s = t, o.object_position = kRest;
    if (h.scene) h.scene(t, seq.phase(), o);
    return o;
  };
  seq.reset();
  judge.start(observed(0));
  judge.onPhase(Phase::Detect);
  for (int k = 0; k < 30 * 200; ++k) {
    const double t = k / 30.0;
    judge.observe(observed(t));
    switch (seq.phase()) {
      case Phase::Detect:
        if (h.detected && t >= h.detect_at_s) {
          seq.enter(Phase::Approach, t), judge.onPhase(Phase::Approach);
        } else if (const auto o = seq.timedOut(t)) {
          return *o;
        }
        break;
      case Phase::Approach:
        if (h.arrives && t >= h.close_at_s) {
          seq.enter(Phase::Close, t), judge.onPhase(Phase::Close);
        } else if (const auto o = seq.timedOut(t)) {
          return *o;
        }
        break;
      case Phase::Close:
      case Phase::Lift: {
        const bool moving = seq.phase() == Phase::Lift && t - seq.phaseStart_s() < 1.5;
        if (!seq.verdictDue(t, moving)) break;
        const RefereeVerdict v{judge.objectKnockedOver(), judge.heldByBothFingers(), judge.touchedBeforeClosing(),
                               judge.objectRise_m(), judge.objectLifted(kSuccessHeight)};
        const SequencerDecision d = seq.decide(v, Eigen::Isometry3d::Identity(), t);
        if (d.outcome) return *d.outcome;
        if (d.lift_to) judge.onPhase(Phase::Lift);
        break;
      }
      case Phase::Done:
        return Outcome::Error;
    }
  }
  ADD_FAILURE() << "the history never ended";
  return Outcome::Error;
}

// Both fingers on the object from the close on; it rises with the gripper in the lift,
// `height_m` in 1.5 s.
void heldAndLifted(double t, Phase p, JudgeObservation& o, double lift_start_s, double height_m) {
  if (p == Phase::Close || p == Phase::Lift) o.left_finger_contact = o.right_finger_contact = o.gripper_contact = true;
  if (p == Phase::Lift) o.object_position.z() += height_m * std::min(1.0, std::max(0.0, t - lift_start_s) / 1.5);
}

History clean(double lift_height_m = 0.15) {
  History h;
  auto lift_start = std::make_shared<double>(-1);
  h.scene = [lift_start, lift_height_m](double t, Phase p, JudgeObservation& o) {
    if (p == Phase::Lift && *lift_start < 0) *lift_start = t;
    heldAndLifted(t, p, o, *lift_start, lift_height_m);
  };
  return h;
}

// `extra` runs after the clean grasp's scene.
History cleanWith(std::function<void(double, Phase, JudgeObservation&)> extra) {
  History h = clean();
  auto base = h.scene;
  h.scene = [base, extra](double t, Phase p, JudgeObservation& o) { base(t, p, o), extra(t, p, o); };
  return h;
}

}  // namespace

TEST(GraspJudge, TheSixOutcomesOfThePaper) {
  for (const JudgeParams& jp : {paperJudge(), harshJudge()}) {
    SCOPED_TRACE(toString(jp.touched_by));
    History not_detected = clean();
    not_detected.detected = false;
    EXPECT_EQ(play(jp, not_detected), Outcome::ObjectNotDetected);

    History lost = clean();
    lost.arrives = false;
    EXPECT_EQ(play(jp, lost), Outcome::GripperLost);

    // The fingers close beside the object: only one of them touches it.
    History missed;
    missed.scene = [](double, Phase p, JudgeObservation& o) {
      if (p == Phase::Close || p == Phase::Lift) o.left_finger_contact = o.gripper_contact = true;
    };
    EXPECT_EQ(play(jp, missed), Outcome::GraspingFailed);

    // Held when closed, slips out as the lift begins: it stays on the table, untouched.
    History slipped;
    slipped.scene = [](double, Phase p, JudgeObservation& o) {
      if (p == Phase::Close) o.left_finger_contact = o.right_finger_contact = o.gripper_contact = true;
    };
    EXPECT_EQ(play(jp, slipped), Outcome::LiftingFailed);

    // The gripper brushes the object during the approach, then grasps and lifts it.
    EXPECT_EQ(play(jp, cleanWith([](double t, Phase p, JudgeObservation& o) {
                     if (p == Phase::Approach && t > 5 && t < 5.2) o.gripper_contact = true, o.toucher = "finger_left";
                   })),
              Outcome::ObjectTouched);

    EXPECT_EQ(play(jp, clean()), Outcome::ObjectNotTouched);
  }
}

TEST(GraspJudge, OnlyContactsBeforeClosingAreTouches) {
  // The fingers pressing on the object while closing is the grasp, not a touch.
  EXPECT_EQ(play(paperJudge(), clean()), Outcome::ObjectNotTouched);
  GraspJudge j(paperJudge());
  JudgeObservation o;
  o.object_position = kRest;
  j.start(o);
  j.onPhase(Phase::Approach);
  o.t_s = 4.25, o.gripper_contact = true, o.toucher = "finger_right";
  j.observe(o);
  EXPECT_TRUE(j.touchedBeforeClosing());
  EXPECT_EQ(j.firstTouch(), "finger_right at 4.250 s");
}

// The paper: "touched" is the gripper's contact; the harsh world counts any arm link.
TEST(GraspJudge, ArmLinkContactIsATouchOnlyInTheHarshWorld) {
  const History forearm = cleanWith([](double t, Phase p, JudgeObservation& o) {
    if (p == Phase::Approach && t > 4 && t < 6) o.arm_contact = true, o.toucher = "forearm";
  });
  EXPECT_EQ(play(paperJudge(), forearm), Outcome::ObjectNotTouched);
  EXPECT_EQ(play(harshJudge(), forearm), Outcome::ObjectTouched);
}

// The paper: lifted is success. The harsh world fails a grasp whose object was pushed
// or tilted past its limits before the lift, even if it is then lifted.
TEST(GraspJudge, PushedOrTiltedButLiftedIsSuccessOnlyInThePaperWorld) {
  const History pushed = cleanWith([](double t, Phase p, JudgeObservation& o) {
    if (p == Phase::Approach && t > 5) o.gripper_contact = t < 6;
    if (t > 5) o.object_position.x() += 0.08;  // pushed 8 cm along the table and stays there
  });
  EXPECT_EQ(play(paperJudge(), pushed), Outcome::ObjectTouched);
  EXPECT_EQ(play(harshJudge(), pushed), Outcome::GraspingFailed);

  const History tilted = cleanWith([](double t, Phase, JudgeObservation& o) {
    if (t > 5) o.object_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  });
  EXPECT_EQ(play(paperJudge(), tilted), Outcome::ObjectNotTouched);
  EXPECT_EQ(play(harshJudge(), tilted), Outcome::GraspingFailed);

  // Within the limits the harsh world passes it too.
  const History nudged = cleanWith([](double t, Phase, JudgeObservation& o) {
    if (t > 5) o.object_position.y() += 0.03;
  });
  EXPECT_EQ(play(harshJudge(), nudged), Outcome::ObjectNotTouched);
}

// The paper: "the object falls while trying to lift it" is the only lifting failure. A
// lift the arm does not finish (5 cm, not 10) with the object held is a success there,
// a failure in the harsh world; an object that falls out during the lift fails both.
TEST(GraspJudge, ALowLiftStillHeldFailsOnlyInTheHarshWorld) {
  EXPECT_EQ(play(paperJudge(), clean(0.05)), Outcome::ObjectNotTouched);
  EXPECT_EQ(play(harshJudge(), clean(0.05)), Outcome::LiftingFailed);
  const History fell = cleanWith([](double t, Phase p, JudgeObservation& o) {
    if (p != Phase::Lift || o.object_position.z() < kRest.z() + 0.05) return;
    o.left_finger_contact = o.right_finger_contact = o.gripper_contact = false;  // out of the fingers at 5 cm
    o.object_position.z() = kRest.z();                                           // back on the table
  });
  for (const JudgeParams& jp : {paperJudge(), harshJudge()}) EXPECT_EQ(play(jp, fell), Outcome::LiftingFailed);
  // Held but never clear of the table (the arm could not lift): no lift in either world.
  EXPECT_EQ(play(paperJudge(), clean(0.005)), Outcome::LiftingFailed);
}

TEST(GraspJudge, ParamsAreParsedAndBadValuesNamed) {
  const auto parse = [](const std::string& yaml) {
    return parseJudgeParams(ConfigNode::parse(yaml, "w.yaml").child("judge"));
  };
  const JudgeParams p = parse(
      "judge: {touched_by: gripper, knock_over_fails: false, max_tilt_rad: 0.3, max_push_m: 0.05, lift_success: held, "
      "off_table_m: 0.02}");
  EXPECT_EQ(p.touched_by, JudgeParams::Toucher::Gripper);
  EXPECT_FALSE(p.knock_over_fails);
  EXPECT_DOUBLE_EQ(p.max_tilt_rad, 0.3);
  EXPECT_DOUBLE_EQ(p.max_push_m, 0.05);
  EXPECT_EQ(p.lift_success, JudgeParams::LiftSuccess::Held);
  EXPECT_DOUBLE_EQ(p.off_table_m, 0.02);
  EXPECT_EQ(parse("judge: {touched_by: arm, knock_over_fails: true, max_tilt_rad: 1, max_push_m: 1, lift_success: "
                  "risen, off_table_m: 0.01}")
                .touched_by,
            JudgeParams::Toucher::Arm);
  for (const char* bad : {"judge: {touched_by: elbow, knock_over_fails: true, max_tilt_rad: 1, max_push_m: 1, "
                          "lift_success: risen, off_table_m: 0.01}",
                          "judge: {touched_by: arm, knock_over_fails: true, max_tilt_rad: 9, max_push_m: 1, "
                          "lift_success: risen, off_table_m: 0.01}",
                          "judge: {touched_by: arm, knock_over_fails: true, max_tilt_rad: 1}",
                          "judge: {touched_by: arm, knock_over_fails: true, max_tilt_rad: 1, max_push_m: 1, "
                          "lift_success: high, off_table_m: 0.01}",
                          "judge: {touched_by: arm, knock_over_fails: true, max_tilt_rad: 1, max_push_m: 1, "
                          "lift_success: held, off_table_m: 0.8}",
                          "judge: {touched_by: arm, knock_over_fails: true, max_tilt_rad: 1, max_push_m: 1, "
                          "lift_success: risen, off_table_m: 0.01, x: 2}"}) {
    try {
      parse(bad);
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("w.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("judge."), std::string::npos) << e.what();
    }
  }
}
