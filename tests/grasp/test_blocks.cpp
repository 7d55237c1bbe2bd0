// The grasp controller's blocks on hand-made inputs: no simulator, no drivers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "../test_util.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/grasp/block_params.h"
#include "vsgrasp/grasp/blocks/approach_plan.h"
#include "vsgrasp/grasp/blocks/camera_focus.h"
#include "vsgrasp/grasp/blocks/grasp_sequencer.h"
#include "vsgrasp/grasp/blocks/gripper_track.h"
#include "vsgrasp/grasp/blocks/object_localiser.h"
#include "vsgrasp/grasp/blocks/visual_servo.h"
#include "vsgrasp/grasp/method_profile.h"

using namespace vsgrasp;

namespace {
GraspConfig config() { return loadGraspConfig(kConfigs + "/grasp.yaml"); }
RobotModel robot() { return loadRobotModel(kConfigs + "/robot.yaml"); }
ObjectSpec bottle() { return loadObjectCatalog(kConfigs + "/objects.yaml").find("water_bottle"); }
// A servo law's parameter as configs/grasp.yaml gives it (servo.LAW.KEY): the laws keep theirs private.
double servoLawParam(const std::string& law, const std::string& key) {
  return ConfigNode::loadFile(kConfigs + "/grasp.yaml").child("servo").child(law).number(key, -1e9, 1e9);
}
const MoveResult kArmRefuses = MoveResult::refused("arm: pose out of reach");

// A resting, confident arm whose grasp centre is at `gripper`, heading for `target`.
ServoInput at(const Eigen::Vector3d& gripper, const Eigen::Vector3d& target, bool last = false) {
  ServoInput in;
  in.gripper = in.nominal = gripper;
  in.target = target;
  in.last_stop = last;
  return in;
}

// Steps until the servo acts (the settle frames), at most `frames` times.
ServoCommand firstAction(VisualServo& s, const ServoInput& in, int frames = 200) {
  ServoCommand c;
  for (int i = 0; i < frames && c.action == ServoAction::None; ++i) c = s.step(in);
  return c;
}
}  // namespace

TEST(GraspConfig, NewFieldsAreReadAndRangeChecked) {
  const GraspConfig c = config();
  EXPECT_DOUBLE_EQ(c.stop_spacing_m, 0.04);
  EXPECT_DOUBLE_EQ(c.unseen_before_search_s, 0.5);
  EXPECT_DOUBLE_EQ(c.lift_motion_timeout_s, 20.0);
  EXPECT_EQ(c.reach_attempts, 3);
  EXPECT_DOUBLE_EQ(c.over_top_clearance_m, 0.0);
  EXPECT_EQ(c.servo_laws.size(), 3u) << "stop_and_look, while_moving and paper_proportional, each from its section";
  EXPECT_EQ(c.servo_laws.count("stop_and_look") + c.servo_laws.count("while_moving") +
                c.servo_laws.count("paper_proportional"),
            3u);
  EXPECT_DOUBLE_EQ(servoLawParam("paper_proportional", "gain"), 0.3);
  EXPECT_DOUBLE_EQ(servoLawParam("while_moving", "time_constant_s"), 0.5);
  EXPECT_DOUBLE_EQ(c.enclosing_spacing_per_slack, 2.8);
  EXPECT_DOUBLE_EQ(c.across_slack_fraction, 0.5);
  struct Case {
    const char* from;
    const char* to;
    const char* field;
  };
  for (const Case& k :
       {Case{"stop_spacing_m: 0.04", "stop_spacing_m: 0", "approach.stop_spacing_m"},
        Case{"unseen_before_search_s: 0.5", "unseen_before_search_s: -1", "track.unseen_before_search_s"},
        Case{"motion_timeout_s: 20.0", "motion_timeout_s: 1e9", "lift.motion_timeout_s"},
        Case{"reach_attempts: 3", "reach_attempts: 0", "servo.reach_attempts"},
        Case{"reach_attempts: 3", "reach_attempts: 2.5", "servo.reach_attempts"},
        Case{"resend_threshold_m: 0.001", "resend_threshold_m: 0.5", "servo.while_moving.resend_threshold_m"},
        Case{"gain: 0.8", "gain: 2", "servo.stop_and_look.gain"},
        Case{"settle_frames: 4", "settle_frames: 4\n    settle_s: 1", "servo.stop_and_look.settle_s"},
        Case{"  while_moving:", "  while_moving_typo:", "servo.while_moving"},
        Case{"over_top_clearance_m: 0.0", "over_top_clearance_m: -0.1", "approach.over_top_clearance_m"},
        Case{"time_constant_s: 0.5", "time_constant_s: 0", "servo.while_moving.time_constant_s"},
        Case{"approach_speed_m_s: 0.08", "approach_speed_m_s: -1", "servo.while_moving.approach_speed_m_s"},
        Case{"gain: 0.3", "gain: 0", "servo.paper_proportional.gain"},
        Case{"  paper_proportional:", "  paper_proportional_typo:", "servo.paper_proportional"},
        Case{"over_top_clearance_m: 0.0", "over_top_clearance_m: tall", "approach.over_top_clearance_m"},
        Case{"enclosing_spacing_per_slack: 2.8", "enclosing_spacing_per_slack: -1",
             "approach.enclosing_spacing_per_slack"},
        Case{"across_slack_fraction: 0.5", "across_slack_fraction: 0", "servo.across_slack_fraction"}}) {
    vsgrasp::test::TempDir dir;
    std::ifstream in(kConfigs + "/grasp.yaml");
    std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = yaml.find(k.from);
    ASSERT_NE(at, std::string::npos) << k.from;
    yaml.replace(at, std::strlen(k.from), k.to);
    std::ofstream(dir / "grasp.yaml") << yaml;
    EXPECT_ERROR_MENTIONS(loadGraspConfig(dir / "grasp.yaml"), k.field);
  }
  vsgrasp::test::TempDir dir;  // a missing field is an error, not a default
  std::ifstream in(kConfigs + "/grasp.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  yaml.replace(yaml.find("  stop_spacing_m"),
               yaml.find('\n', yaml.find("  stop_spacing_m")) - yaml.find("  stop_spacing_m") + 1, "");
  std::ofstream(dir / "grasp.yaml") << yaml;
  EXPECT_ERROR_MENTIONS(loadGraspConfig(dir / "grasp.yaml"), "stop_spacing_m");
}

TEST(ApproachPlan, StopsEverySpacingFromAboveThePreGraspPoseToTheGraspPose) {
  GraspConfig c = config();
  c.enclosing_spacing_per_slack = 0;  // uniform spacing (the enclosing stretch: the test below)
  const RobotModel rm = robot();
  const ObjectSpec o = bottle();
  const Eigen::Vector3d object(0.6, 0.1, 0.1);
  for (double spacing : {0.04, 0.05, 0.5}) {
    c.stop_spacing_m = spacing;
    c.over_top_clearance_m = spacing == 0.05 ? 0.0 : 0.07;  // 0: off, the stop is pre_grasp_height_m above
    ApproachPlan plan(approachPlanParams(c, true), rm.gripper);
    plan.plan(object, o);
    const int stops = int(std::ceil(c.pre_grasp_distance_m / spacing));
    ASSERT_EQ(plan.waypoints().size(), std::size_t(stops + 1 + 1)) << spacing;
    const double centre_z = object.z() - o.height_m / 2 + c.grasp_height_fraction * o.height_m;
    const Eigen::Isometry3d grasp = graspPose(object, centre_z, o.diameter_m / 2, c, rm.gripper);
    EXPECT_TRUE(plan.waypoints().back().isApprox(grasp, 1e-12)) << "ends at the grasp pose";
    // The first waypoint is above the pre-grasp stop (and above the bottle's top), the second at it.
    const auto& w = plan.waypoints();
    const double top_z = object.z() + o.height_m / 2;
    const double above = c.over_top_clearance_m > 0
                             ? std::max(c.pre_grasp_height_m, top_z + c.over_top_clearance_m - centre_z)
                             : c.pre_grasp_height_m;
    EXPECT_NEAR((w[0].translation() - w[1].translation()).z(), above, 1e-12);
    if (c.over_top_clearance_m > 0) {
      EXPECT_GT(above, c.pre_grasp_height_m) << "the 23 cm bottle's top decides";
      EXPECT_NEAR(w[0].translation().z(), top_z + c.over_top_clearance_m, 1e-12);
    }
    EXPECT_NEAR((w[1].translation() - grasp.translation()).norm(), c.pre_grasp_distance_m, 1e-12);
    for (std::size_t k = 2; k < w.size(); ++k)
      EXPECT_LE((w[k].translation() - w[k - 1].translation()).norm(), spacing + 1e-12);
  }
  c.pre_grasp_height_m = 0;  // straight in: no waypoint above
  c.stop_spacing_m = 0.04;
  ApproachPlan plan(approachPlanParams(c, true), rm.gripper);
  plan.plan(object, o);
  EXPECT_EQ(plan.waypoints().size(), std::size_t(std::ceil(c.pre_grasp_distance_m / 0.04) + 1));
  // Unreachable stops are skipped up to the last one; the target is the stop's grasp centre.
  std::size_t skipped = 0;
  while (plan.skip()) ++skipped;
  EXPECT_EQ(skipped, plan.waypoints().size() - 1);
  EXPECT_TRUE(plan.last());
  EXPECT_TRUE(plan.target().isApprox(plan.waypoints().back() * graspCentreInGripper(rm.gripper)));
}

TEST(ApproachPlan, WhereTheFingersPassANarrowSlackObjectStopsAreAtMostSpacingTimesTheSlackApart) {
  GraspConfig c = config();
  const RobotModel rm = robot();
  const ObjectCatalog cat = loadObjectCatalog(kConfigs + "/objects.yaml");
  const Eigen::Vector3d object(0.6, 0.1, 0.1);
  const GripperGeometry& g = rm.gripper;
  ASSERT_GT(c.enclosing_spacing_per_slack, 0);
  for (const char* name : {"coffee_can", "detergent_bottle", "water_bottle"}) {
    const ObjectSpec o = cat.find(name);
    const double slack = (g.width_m - g.finger_width_m - o.diameter_m) / 2;
    const double fine = c.enclosing_spacing_per_slack * slack;
    const double r = o.diameter_m / 2;
    const double enclosing = g.finger_length_m - std::min(r + c.palm_clearance_m, g.finger_length_m - 0.01) + r;
    ApproachPlan plan(approachPlanParams(c, true), g);
    plan.plan(object, o);
    const auto& w = plan.waypoints();
    const Eigen::Vector3d grasp = w.back().translation();
    EXPECT_NEAR((w[1].translation() - grasp).norm(), c.pre_grasp_distance_m, 1e-12) << name;
    int in_stretch = 0;
    for (std::size_t k = 1; k < w.size(); ++k) {
      while (plan.stop() < k) plan.advance();
      const double back = (w[k].translation() - grasp).norm();
      const bool inside = fine < c.stop_spacing_m && back <= enclosing + 1e-9;
      EXPECT_NEAR(plan.acrossTolerance_m(), inside ? c.across_slack_fraction * slack : 0.0, 1e-12) << name << " " << k;
      if (k < 2) continue;
      const double step = (w[k].translation() - w[k - 1].translation()).norm();
      const double prev_back = (w[k - 1].translation() - grasp).norm();
      EXPECT_LE(step, c.stop_spacing_m + 1e-12) << name << " " << k;
      if (fine < c.stop_spacing_m && prev_back <= enclosing + 1e-9) {
        EXPECT_LE(step, fine + 1e-12) << name << " " << k;
        ++in_stretch;
      }
    }
    if (std::string(name) == "water_bottle") {  // 20 mm of slack: 2.8 x 20 mm > 4 cm, the plan of old
      EXPECT_EQ(in_stretch, 0);
      EXPECT_EQ(w.size(), std::size_t(std::ceil(c.pre_grasp_distance_m / c.stop_spacing_m) + 2));
    } else {
      EXPECT_GE(in_stretch, int(std::ceil(enclosing / fine - 1e-9))) << name;
    }
    EXPECT_TRUE(plan.acrossAxis().isApprox(w.back().linear().col(0))) << name;
  }
  // Off (0): the coffee can gets the stops of old.
  c.enclosing_spacing_per_slack = 0;
  ApproachPlan off(approachPlanParams(c, true), g);
  off.plan(object, cat.find("coffee_can"));
  EXPECT_EQ(off.waypoints().size(), std::size_t(std::ceil(c.pre_grasp_distance_m / c.stop_spacing_m) + 2));
  for (std::size_t k = 0; k < off.waypoints().size(); ++k, off.advance()) EXPECT_EQ(off.acrossTolerance_m(), 0.0);
}

TEST(VisualServo, InTheEnclosingStretchAnErrorAcrossTheOpeningBeyondItsToleranceIsCorrected) {
  const GraspConfig c = config();
  const Eigen::Vector3d target(0.6, 0, 0.1), across(0, 1, 0);
  const double tol = 0.0025;
  auto with = [&](const Eigen::Vector3d& error, bool last) {
    ServoInput in = at(target + error, target, last);
    in.across_axis = across, in.across_tolerance_m = tol;
    return in;
  };
  for (const bool last : {false, true}) {
    // 4 mm across: within the last stop's 8 mm, beyond the 2.5 mm across: a correction.
    VisualServo s = makeVisualServo(c, true);
    const ServoCommand cmd = firstAction(s, with(Eigen::Vector3d(0, 0.004, 0), last));
    ASSERT_EQ(cmd.action, ServoAction::MoveTo) << last;
    EXPECT_NEAR(cmd.pose.translation().y(), -servoLawParam("stop_and_look", "gain") * 0.004, 1e-12);
    // The same 4 mm along the approach or up: no test across, on or close.
    VisualServo t = makeVisualServo(c, true);
    EXPECT_EQ(firstAction(t, with(Eigen::Vector3d(0.004, 0, 0), last)).action,
              last ? ServoAction::Close : ServoAction::NextStop);
    VisualServo u = makeVisualServo(c, true);
    EXPECT_EQ(firstAction(u, with(Eigen::Vector3d(0, 0.002, 0.004), last)).action,
              last ? ServoAction::Close : ServoAction::NextStop);
    // Corrections spent at this stop: the test across is waived.
    VisualServo v = makeVisualServo(c, true);
    ServoInput in = with(Eigen::Vector3d(0, 0.004, 0), last);
    for (int k = 0; k < servoLawParam("stop_and_look", "max_corrections"); ++k) {
      ASSERT_EQ(firstAction(v, in).action, ServoAction::MoveTo) << k;
      v.answer(MoveResult::taken());
    }
    EXPECT_EQ(firstAction(v, in).action, last ? ServoAction::Close : ServoAction::NextStop);
  }
}

TEST(ApproachPlan, AnUnreachablePreGraspStopOfTheOneMoveApproachComesCloserInSpacingSteps) {
  GraspConfig c = config();
  c.pre_grasp_distance_m = 0.12, c.stop_spacing_m = 0.04;
  const RobotModel rm = robot();
  ApproachPlan plan(approachPlanParams(c, false), rm.gripper);  // no stops along: above, pre-grasp stop, grasp pose
  plan.plan(Eigen::Vector3d(0.5, 0.0, 0.1), bottle());
  ASSERT_EQ(plan.waypoints().size(), 3u);
  const Eigen::Vector3d grasp = plan.waypoints().back().translation();
  const Eigen::Vector3d back = plan.waypoints().back().linear().col(2);
  ASSERT_TRUE(plan.skip());  // the stop above is dropped, not lowered
  EXPECT_TRUE(plan.current().isApprox(plan.waypoints()[1], 1e-12));
  EXPECT_NEAR((plan.current().translation() - grasp).norm(), 0.12, 1e-9);
  for (double d : {0.08, 0.04}) {  // nearer along the approach, orientation kept
    ASSERT_TRUE(plan.skip());
    EXPECT_FALSE(plan.last());
    EXPECT_TRUE((plan.current().translation() - (grasp + back * d)).isZero(1e-9)) << d;
    EXPECT_TRUE(plan.current().linear().isApprox(plan.waypoints().back().linear(), 1e-12));
  }
  ASSERT_TRUE(plan.skip());  // 4 cm from the grasp: dropped
  EXPECT_TRUE(plan.last());
  EXPECT_FALSE(plan.skip());
}

TEST(VisualServo, ClipsALargeErrorToMaxCorrectionAfterTheSettleFrames) {
  const GraspConfig c = config();
  VisualServo s = makeVisualServo(c, true);
  const ServoInput in = at({0.5, 0, 0.1}, {0.6, 0, 0.1});  // 10 cm short
  for (int i = 1; i < servoLawParam("stop_and_look", "settle_frames"); ++i)
    EXPECT_EQ(s.step(in).action, ServoAction::None) << "settling, frame " << i;
  const ServoCommand cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo);
  ASSERT_GT(servoLawParam("stop_and_look", "gain") * 0.1, c.max_correction_m) << "the test needs a clipped correction";
  EXPECT_NEAR(cmd.pose.translation().norm(), c.max_correction_m, 1e-12);
  EXPECT_NEAR(cmd.pose.translation().x(), c.max_correction_m, 1e-12) << "along the error";
  s.answer(MoveResult::taken());
  EXPECT_EQ(s.corrections(), 1);
  // A small error: gain times the error, no clipping.
  VisualServo n = makeVisualServo(c, false);  // NVGG: no settle frames
  const ServoCommand small = n.step(at({0.5, 0, 0.1}, {0.52, 0, 0.1}));
  ASSERT_EQ(small.action, ServoAction::MoveTo);
  EXPECT_NEAR(small.pose.translation().x(), servoLawParam("stop_and_look", "gain") * 0.02, 1e-12);
}

TEST(VisualServo, StopsAndWaitsWhenUncertainOrUnseen) {
  const GraspConfig c = config();
  VisualServo s = makeVisualServo(c, true);
  ServoInput in = at({0.5, 0, 0.1}, {0.6, 0, 0.1});
  in.confident = false;
  in.arm_moving = true;
  const ServoCommand stop = s.step(in);
  EXPECT_EQ(stop.action, ServoAction::Stop);
  EXPECT_TRUE(stop.waiting);
  EXPECT_EQ(s.waits(), 1);
  in.arm_moving = false;  // at rest, still uncertain: wait without commands
  for (int i = 0; i < 10; ++i) {
    const ServoCommand w = s.step(in);
    EXPECT_EQ(w.action, ServoAction::None);
    EXPECT_TRUE(w.waiting);
  }
  EXPECT_EQ(s.waits(), 1) << "only a moving arm is stopped";
  in.confident = true, in.seen = false;  // never seen: go on to the stop, wait there
  EXPECT_EQ(s.step(in).action, ServoAction::None);
  EXPECT_TRUE(s.step(in).waiting);
  in.arm_moving = true;
  EXPECT_FALSE(s.step(in).waiting);
  EXPECT_EQ(s.step(in).action, ServoAction::None);
}

TEST(VisualServo, HalvesAnUnreachableCorrectionThenGivesUpAtThisStop) {
  const GraspConfig c = config();
  VisualServo s = makeVisualServo(c, false);
  ServoInput in = at({0.5, 0, 0.1}, {0.52, 0, 0.1});
  in.nominal = {0.49, 0, 0.1};  // the controller believes 1 cm less
  ServoCommand cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo);
  const double first = cmd.pose.translation().x();
  for (int k = 1; k < c.reach_attempts; ++k) {
    cmd = s.answer(kArmRefuses);
    ASSERT_EQ(cmd.action, ServoAction::MoveTo) << "attempt " << k;
    EXPECT_NEAR(cmd.pose.translation().x(), first / std::pow(2.0, k), 1e-12);
  }
  EXPECT_EQ(s.answer(kArmRefuses).action, ServoAction::None) << "after reach_attempts tries";
  EXPECT_EQ(s.unreachable(), c.reach_attempts);
  EXPECT_EQ(s.corrections(), 0);
  // Given up on better at this stop: on to the next, keeping the correction learnt so far.
  const ServoCommand next = s.step(in);
  ASSERT_EQ(next.action, ServoAction::NextStop);
  EXPECT_TRUE(next.correction.isApprox(Eigen::Vector3d(-0.01, 0, 0), 1e-12));
  // At the last stop it waits for the arrival timeout instead.
  VisualServo t = makeVisualServo(c, false);
  in.last_stop = true;
  t.step(in);
  for (int k = 0; k < c.reach_attempts; ++k) t.answer(kArmRefuses);
  EXPECT_EQ(t.step(in).action, ServoAction::None);
}

TEST(VisualServo, ClosesWithinToleranceAtTheLastStop) {
  const GraspConfig c = config();
  VisualServo s = makeVisualServo(c, true);
  const Eigen::Vector3d target(0.6, 0, 0.1);
  const ServoInput near = at(target + Eigen::Vector3d(0, 0.5 * c.tolerance_m, 0), target, true);
  const ServoCommand cmd = firstAction(s, near);
  ASSERT_EQ(cmd.action, ServoAction::Close);
  EXPECT_NEAR(cmd.error_m, 0.5 * c.tolerance_m, 1e-12);
  // The same error at an intermediate stop is within its (wider) tolerance: next stop.
  VisualServo w = makeVisualServo(c, true);
  EXPECT_EQ(firstAction(w, at(near.gripper, target, false)).action, ServoAction::NextStop);
  // Between the two tolerances: correct at the last stop.
  VisualServo x = makeVisualServo(c, true);
  const double between = 0.5 * (c.tolerance_m + c.waypoint_tolerance_m);
  EXPECT_EQ(firstAction(x, at(target + Eigen::Vector3d(between, 0, 0), target, true)).action, ServoAction::MoveTo);
}

TEST(CameraFocus, DoesNothingInsideTheDeadband) {
  GraspConfig c = config();
  const PanTiltGeometry g = robot().pan_tilt;
  const Eigen::Isometry3d T = cameraPoseInBase(g, 0.1, 0.3);
  const CameraFocus focus(g, cameraFocusParams(c));
  const double inside = 0.5 * c.camera_deadband_rad, outside = 3 * c.camera_deadband_rad;
  EXPECT_FALSE(focus.step(T * Eigen::Vector3d(std::tan(inside), 0, 1), T)) << "inside the deadband";
  const Eigen::Vector3d off = T * Eigen::Vector3d(std::tan(outside), 0, 1);
  const auto cmd = focus.step(off, T);
  ASSERT_TRUE(cmd) << "outside the deadband";
  EXPECT_TRUE(cmd->isApprox(panTiltLookingAt(g, off)));
  // Commanded there, the point is (nearly) centred: no further command.
  EXPECT_FALSE(focus.step(off, cameraPoseInBase(g, cmd->x(), cmd->y())));
  c.camera_focus = false;
  EXPECT_FALSE(CameraFocus(g, cameraFocusParams(c)).step(off, T)) << "focusing off";
}

TEST(GraspSequencer, TimeoutsOfDetectionAndArrival) {
  const GraspConfig c = config();
  GraspSequencer s(sequencerParams(c));
  s.reset();
  EXPECT_FALSE(s.timedOut(c.detection_timeout_s - 0.01));
  EXPECT_EQ(s.timedOut(c.detection_timeout_s + 0.01), Outcome::ObjectNotDetected);
  s.enter(Phase::Approach, 2.0);  // the arrival timeout counts from the approach's start
  EXPECT_FALSE(s.timedOut(2.0 + c.arrival_timeout_s - 0.01));
  EXPECT_EQ(s.timedOut(2.0 + c.arrival_timeout_s + 0.01), Outcome::GripperLost);
  EXPECT_FALSE(s.closeOnTimeout(2.0 + c.arrival_timeout_s + 0.01)) << "VGG: lost, not closed";
}

// NVGG has no gripper track, so it cannot lose one: past the arrival timeout it closes
// where the arm is, and the judge decides (the paper's NVGG has no "gripper lost").
TEST(GraspSequencer, NvggClosesAtTheArrivalTimeoutInsteadOfLosingTheGripper) {
  const GraspConfig c = config();
  GraspSequencer s(sequencerParams(c, /*gripper_tracked=*/false));
  s.reset();
  EXPECT_EQ(s.timedOut(c.detection_timeout_s + 0.01), Outcome::ObjectNotDetected) << "detection is the same";
  EXPECT_FALSE(s.closeOnTimeout(c.detection_timeout_s + 0.01)) << "only in the approach";
  s.enter(Phase::Approach, 2.0);
  EXPECT_FALSE(s.closeOnTimeout(2.0 + c.arrival_timeout_s - 0.01));
  EXPECT_TRUE(s.closeOnTimeout(2.0 + c.arrival_timeout_s + 0.01));
  EXPECT_FALSE(s.timedOut(2.0 + c.arrival_timeout_s + 0.01));
}

TEST(GraspSequencer, CloseThenLiftThenJudge) {
  const GraspConfig c = config();
  GraspSequencer s(sequencerParams(c));
  s.reset();
  s.enter(Phase::Close, 10.0);
  EXPECT_FALSE(s.verdictDue(10.0 + 0.5 * c.close_time_s, false)) << "still closing";
  ASSERT_TRUE(s.verdictDue(10.0 + c.close_time_s, false));
  RefereeVerdict held;
  held.held_by_both_fingers = true;
  RefereeVerdict knocked = held;
  knocked.knocked_over = true;
  EXPECT_EQ(GraspSequencer(s).decide(knocked, Eigen::Isometry3d::Identity(), 11.0).outcome, Outcome::GraspingFailed);
  EXPECT_EQ(GraspSequencer(s).decide(RefereeVerdict(), Eigen::Isometry3d::Identity(), 11.0).outcome,
            Outcome::GraspingFailed)
      << "not held by both fingers";
  Eigen::Isometry3d commanded = Eigen::Isometry3d::Identity();
  commanded.translation() = Eigen::Vector3d(0.5, 0.1, 0.05);
  const SequencerDecision lift = s.decide(held, commanded, 11.0);
  EXPECT_FALSE(lift.outcome);
  ASSERT_TRUE(lift.lift_to);
  EXPECT_TRUE(lift.lift_to->translation().isApprox(Eigen::Vector3d(0.5, 0.1, 0.05 + c.lift_height_m)));
  EXPECT_EQ(s.phase(), Phase::Lift);
  // The arm still moves: judged only after the lift's motion timeout, then held for hold_s.
  EXPECT_FALSE(s.verdictDue(11.0 + 0.5 * c.lift_motion_timeout_s, true));
  EXPECT_FALSE(s.verdictDue(11.0 + c.lift_motion_timeout_s, true)) << "came to rest (timeout) now; hold first";
  EXPECT_TRUE(s.verdictDue(11.0 + c.lift_motion_timeout_s + c.lift_hold_s, true));
  RefereeVerdict risen = held;  // what "lifted" is is the referee's rule (test_judge.cpp)
  risen.rise_m = c.lift_success_height_m + 0.01, risen.lifted = true;
  RefereeVerdict dropped = risen;
  dropped.held_by_both_fingers = dropped.lifted = false;
  EXPECT_EQ(GraspSequencer(s).decide(dropped, commanded, 40.0).outcome, Outcome::LiftingFailed);
  RefereeVerdict touched = risen;
  touched.touched_before_closing = true;
  EXPECT_EQ(GraspSequencer(s).decide(touched, commanded, 40.0).outcome, Outcome::ObjectTouched);
  EXPECT_EQ(s.decide(risen, commanded, 40.0).outcome, Outcome::ObjectNotTouched);
  EXPECT_EQ(s.phase(), Phase::Done);
}

TEST(GraspSequencer, LiftAtRestIsJudgedAfterTheHold) {
  const GraspConfig c = config();
  GraspSequencer s(sequencerParams(c));
  s.reset();
  s.enter(Phase::Lift, 5.0);
  EXPECT_FALSE(s.verdictDue(5.5, true)) << "moving";
  EXPECT_FALSE(s.verdictDue(6.0, false)) << "at rest from now";
  EXPECT_FALSE(s.verdictDue(6.0 + 0.5 * c.lift_hold_s, false));
  EXPECT_TRUE(s.verdictDue(6.0 + c.lift_hold_s, false));
}

namespace {
using vsgrasp::test::smallCamera;
}  // namespace

TEST(GripperTrack, GrowsItsSearchMarginOnlyAfterTheUnseenTime) {
  const GraspConfig c = config();
  const RobotModel rm = robot();
  const GripperTrackerParams p = loadGripperTrackerParams(kConfigs + "/perception.yaml");
  GripperTrack track(p, rm.gripper, gripperTrackParams(c));
  track.reset();
  const Eigen::Isometry3d pose = vsgrasp::test::sideGrasp({0.55, 0.0, 0.1});
  const Eigen::Vector3d centre = pose * graspCentreInGripper(rm.gripper);
  track.start(centre, 100.0, 0.0);
  RgbdFrame f = makeEmptyFrame(smallCamera());  // nothing to see: the fingers stay unseen
  f.pose_known = true;
  f.T_base_camera = cameraPoseInBase(rm.pan_tilt, 0, 0.5);
  TrackInput in;
  in.estimated_pose = pose;
  in.opening_m = rm.gripper.max_opening_m;
  in.debug_wanted = true;
  double trace = 0;
  for (double t = 0.1; t < 2.0; t += 0.1) {
    f.stamp_s = 100.0 + t;
    in.t_s = t;
    const TrackOutput o = track.update(f, in);
    EXPECT_EQ(o.fingers_seen, 0);
    EXPECT_FALSE(o.failure.empty());
    EXPECT_FALSE(o.acquired);
    EXPECT_EQ(o.event, TrackEvent::None) << "no first detection, so no loss either";
    EXPECT_FALSE(o.confident);
    EXPECT_TRUE(o.look_at.isApprox(centre)) << "unconfident and no offset learnt: the controller's estimate";
    EXPECT_GT(o.covariance.trace(), trace) << "failures inflate the covariance";
    trace = o.covariance.trace();
    const double expected =
        t <= c.unseen_before_search_s + 1e-9
            ? rm.gripper.max_error_m
            : std::min(p.max_search_margin_m,
                       rm.gripper.max_error_m + p.search_growth_m_s * (t - c.unseen_before_search_s));
    EXPECT_NEAR(o.margin_m, expected, 1e-9) << "t = " << t;
  }
  EXPECT_EQ(track.lastSeen_s(), 0.0);
  EXPECT_GT(track.searchMargin(2.0), rm.gripper.max_error_m);
}

namespace {
// A database the detector accepts (one reference without features): for tests of the filter side.
ReferenceDatabase oneEmptyReference(const ObjectSpec& o, const DetectorParams& d) {
  ReferenceDatabase db;
  db.object = o.name;
  db.feature_params = d.features;
  db.references.emplace_back();
  return db;
}
}  // namespace

TEST(ObjectLocaliser, ReliableAfterConsistentDetectionsAndLatchesTheFirst) {
  const ObjectSpec o = bottle();
  const DetectorParams d = loadDetectorParams(kConfigs + "/perception.yaml");
  const PositionFilterParams fp = loadPositionFilterParams(kConfigs + "/perception.yaml");
  ObjectLocaliser loc(d, fp, o, oneEmptyReference(o, d), 1);
  loc.reset();
  RgbdFrame empty = makeEmptyFrame(smallCamera());
  empty.pose_known = true;
  const LocaliserOutput none = loc.step(empty, 0.0);
  EXPECT_EQ(none.detections, 0);
  EXPECT_FALSE(none.estimate);
  EXPECT_FALSE(none.reliable());
  const Eigen::Vector3d h(0.6, 0.1, 0.1);
  int reliable_at = -1;
  for (int i = 0; i < 20 && reliable_at < 0; ++i) {
    ObjectDetection x;
    x.h = h + Eigen::Vector3d(0.001 * (i % 3), -0.001 * (i % 2), 0);  // a millimetre of noise
    x.q = 40, x.t = 0.034 * i;
    const LocaliserOutput out = loc.update({x}, x.t, x.t);
    EXPECT_EQ(out.detections, 1);
    ASSERT_TRUE(out.estimate);
    if (out.reliable()) reliable_at = i;
  }
  ASSERT_GE(reliable_at, fp.min_entries - 1 + fp.rejected) << "not before the filter holds enough entries";
  ASSERT_TRUE(loc.object());
  EXPECT_LT((*loc.object() - h).norm(), 0.003);
  EXPECT_DOUBLE_EQ(loc.detectTime_s(), 0.034 * reliable_at);
  // Scattered detections (10 cm apart) never become reliable.
  ObjectLocaliser scattered(d, fp, o, oneEmptyReference(o, d), 1);
  for (int i = 0; i < 20; ++i) {
    ObjectDetection x;
    x.h = h + Eigen::Vector3d(0.1 * (i % 2), 0.1 * ((i / 2) % 2), 0);
    x.q = 40, x.t = 0.034 * i;
    EXPECT_FALSE(scattered.update({x}, x.t, x.t).reliable()) << i;
  }
  EXPECT_FALSE(scattered.object());
}

// --- Method profiles (configs/profiles/): the paper's switches, block by block.

namespace {
GraspConfig paperConfig() {
  GraspConfig c = config();
  RobotModel rm = robot();
  applyMethodProfile(loadMethodProfile("paper", kConfigs), c, rm);
  return c;
}
// Moving towards the stop at (0.58, 0, 0.1) with the arm's request there, the gripper
// seen at (0.50, 0, 0.1), `offset` off the controller's estimate; t = 2 s.
ServoInput movingWithAnOffset(const Eigen::Vector3d& offset) {
  ServoInput in = at({0.50, 0.00, 0.1}, {0.60, 0, 0.1});
  in.nominal = in.gripper + offset;
  in.arm_moving = true;
  in.stop_pose.translation() = Eigen::Vector3d(0.58, 0, 0.1);
  in.commanded_pose = in.stop_pose;
  in.t_s = 2.0;
  return in;
}
// The paper profile with our while_moving law (its tests).
GraspConfig whileMovingConfig() {
  GraspConfig c = paperConfig();
  c.servo_law = "while_moving";
  return c;
}
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
}  // namespace

// Every perception switch between the paper's method as written and ours: the paper
// profile sets each to the paper's value, perception.yaml (ours, which the vsgrasp profile
// leaves as it is) holds another, and the loaders see the paper's.
TEST(MethodProfile, ThePaperProfileSetsEveryPerceptionSwitchToThePapersValue) {
  struct Switch {
    const char *field, *paper;
  };
  const Switch switches[] = {{"roi.depth_edges.threshold_mode", "fixed"},
                             {"roi.depth_edges.convex_threshold_mm_per_px2", "0.22"},
                             {"roi.depth_edges.concave_threshold_mm_per_px2", "0.22"},
                             {"roi.superpixels.restore_band_px", "0"},
                             {"roi.support_plane.enabled", "false"},
                             {"roi.junction_split.enabled", "false"},
                             {"roi.part_merge.enabled", "false"},
                             {"roi.require_support", "false"},
                             {"features.upsample", "false"},
                             {"matching.homography_sanity", "false"},
                             {"matching.hough_precheck", "false"},
                             {"database.compete_other_objects", "false"},
                             {"database.detections_per_roi", "best_reference"},
                             {"position_filter.min_entries", "1"}};
  const MethodProfile paper = loadMethodProfile("paper", kConfigs), ours = loadMethodProfile("vsgrasp", kConfigs);
  ASSERT_TRUE(paper.perception);
  EXPECT_TRUE(!ours.perception || ours.perception->keys().empty()) << "ours: perception.yaml as it is";
  EXPECT_EQ(paper.perception->keys().size(), std::size(switches)) << "a switch the test does not list";
  const ConfigNode yaml = ConfigNode::loadFile(kConfigs + "/perception.yaml");
  for (const Switch& sw : switches) {
    SCOPED_TRACE(sw.field);
    EXPECT_EQ(paper.perception->text(sw.field), sw.paper);
    std::string f = sw.field;
    ConfigNode at = yaml;
    for (std::size_t dot; (dot = f.find('.')) != std::string::npos; f = f.substr(dot + 1))
      at = at.child(f.substr(0, dot));
    EXPECT_NE(at.text(f), sw.paper) << "perception.yaml (ours) holds the paper's value: not a switch";
  }
  const ConfigNode p = perceptionConfig(kConfigs, paper), o = perceptionConfig(kConfigs, ours);
  const DetectorParams dp = loadDetectorParams(p), ours_p = loadDetectorParams(o);
  EXPECT_EQ(dp.roi.edges.mode, DepthEdgeParams::Mode::Fixed);
  EXPECT_EQ(dp.roi.edges.concave_threshold_mm_px2, dp.roi.edges.convex_threshold_mm_px2) << "one threshold on |D2|";
  EXPECT_EQ(dp.roi.superpixels.restore_band_px, 0);
  EXPECT_FALSE(dp.roi.support.enabled || dp.roi.junction.enabled || dp.roi.merge.enabled ||
               dp.roi.region_support.require_support || dp.features.upsample || dp.matching.homography_sanity ||
               dp.matching.hough_precheck || dp.database.compete_other_objects);
  EXPECT_EQ(dp.database.detections_per_roi, DatabaseParams::PerRoi::BestReference);
  EXPECT_EQ(loadPositionFilterParams(p).min_entries, 1);
  EXPECT_EQ(ours_p.roi.edges.mode, DepthEdgeParams::Mode::NoiseScaled);
  EXPECT_TRUE(ours_p.roi.support.enabled && ours_p.roi.junction.enabled && ours_p.roi.merge.enabled &&
              ours_p.roi.region_support.require_support && ours_p.features.upsample &&
              ours_p.matching.homography_sanity && ours_p.matching.hough_precheck &&
              ours_p.database.compete_other_objects);
  EXPECT_EQ(ours_p.database.detections_per_roi, DatabaseParams::PerRoi::EveryReference);
  EXPECT_GT(loadPositionFilterParams(o).min_entries, 1);
  // A profile key that names no perception.yaml field fails where it is applied, naming it.
  vsgrasp::test::TempDir dir;
  std::string text = slurp(kConfigs + "/profiles/paper.yaml");
  text.replace(text.find("roi.part_merge.enabled"), std::strlen("roi.part_merge.enabled"), "roi.part_merge.enable");
  std::ofstream(dir / "p.yaml") << text;
  EXPECT_ERROR_MENTIONS(perceptionConfig(kConfigs, loadMethodProfile(dir / "p.yaml", kConfigs)), "p.yaml",
                        "perception.roi.part_merge.enable", "names no field");
}

TEST(MethodProfile, PaperAndVsgraspSetEverySwitchTheirWay) {
  const MethodProfile paper = loadMethodProfile("paper", kConfigs), ours = loadMethodProfile("vsgrasp", kConfigs);
  EXPECT_EQ(paper.name, "paper");
  EXPECT_EQ(ours.name, "vsgrasp");
  EXPECT_EQ(paper.servo_law, "paper_proportional");
  EXPECT_EQ(ours.servo_law, "stop_and_look");
  EXPECT_TRUE(paper.finger_spaces_at_estimate && paper.constant_search_margin && paper.finger_position_pixel_mean &&
              paper.home_facing_placement && paper.elbow_preference);  // the arm's redundancy: see paper.yaml
  // Both pair a frame with the arm's pose at its exposure: the paper stamps its measurements (paper.yaml says why).
  EXPECT_FALSE(paper.arm_pose_on_arrival);
  EXPECT_FALSE(ours.finger_spaces_at_estimate || ours.constant_search_margin || ours.finger_position_pixel_mean ||
               ours.arm_pose_on_arrival || ours.home_facing_placement || !ours.elbow_preference);
  // Ours keeps robot.yaml's mount (the scene's); the paper's camera stands above the arm's base.
  EXPECT_TRUE(ours.pan_axis_in_base_m.isApprox(robot().pan_tilt.pan_axis_in_base, 0));
  EXPECT_NEAR(paper.pan_axis_in_base_m.y(), 0.0, 1e-12);
  // Applied: vsgrasp leaves a grasp.yaml config as it was, paper sets the task's switches and the mount.
  GraspConfig c = config();
  RobotModel rm = robot();
  applyMethodProfile(ours, c, rm);
  EXPECT_FALSE(c.finger_spaces_at_estimate || c.constant_search_margin || c.finger_position_pixel_mean ||
               c.arm_pose_on_arrival);
  EXPECT_EQ(c.servo_law, "stop_and_look");
  EXPECT_TRUE(GripperTrack::withFingerPosition({}, gripperTrackParams(c)).correct_seen_faces);
  applyMethodProfile(paper, c, rm);
  EXPECT_TRUE(c.finger_spaces_at_estimate && c.constant_search_margin && c.finger_position_pixel_mean);
  EXPECT_FALSE(c.arm_pose_on_arrival);
  EXPECT_EQ(c.servo_law, "paper_proportional");
  EXPECT_FALSE(GripperTrack::withFingerPosition({}, gripperTrackParams(c)).correct_seen_faces);
  EXPECT_TRUE(rm.pan_tilt.pan_axis_in_base.isApprox(paper.pan_axis_in_base_m, 0));
  // Epsilon, the finger spaces' margin, is the profile's: the paper's arm accuracy (3 cm), ours 4 cm.
  EXPECT_DOUBLE_EQ(rm.gripper.max_error_m, paper.epsilon_m);
  EXPECT_LT(paper.epsilon_m, ours.epsilon_m);
  applyMethodProfile(ours, c, rm);
  EXPECT_DOUBLE_EQ(rm.gripper.max_error_m, ours.epsilon_m);
  // A path works as well as a name (ablation profiles written by scripts).
  EXPECT_EQ(loadMethodProfile(kConfigs + "/profiles/paper.yaml", "/nowhere").name, "paper");
}

TEST(MethodProfile, EveryFieldIsRequiredAndBadValuesAreNamed) {
  const std::string yaml = slurp(kConfigs + "/profiles/paper.yaml");
  for (const char* field : {"name", "finger_spaces", "search_margin", "arm_pose", "finger_position", "epsilon_m", "law",
                            "pan_axis_in_base_m", "home", "elbow_preference"}) {
    vsgrasp::test::TempDir dir;
    std::string cut = yaml;
    const std::size_t at = cut.find(std::string(field) + ":");
    ASSERT_NE(at, std::string::npos) << field;
    const std::size_t line = cut.rfind('\n', at) + 1;  // the whole line, indentation too
    cut.erase(line, cut.find('\n', at) - line + 1);
    std::ofstream(dir / "p.yaml") << cut;
    // The only field of servo or arm gone leaves the map empty: then the map itself is missing.
    const char* named = !std::strcmp(field, "elbow_preference") ? "'arm'"
                        : !std::strcmp(field, "law")            ? "'servo'"
                                                                : field;
    EXPECT_ERROR_MENTIONS(loadMethodProfile(dir / "p.yaml", kConfigs), named);
  }
  struct Bad {
    const char *from, *to, *field;
  };
  for (const Bad& b : {Bad{"law: paper_proportional", "law: sometimes",
                           "servo.law': unknown servo law 'sometimes' (known: stop_and_look, while_moving, "
                           "paper_proportional)"},
                       Bad{"finger_spaces: at_estimate", "finger_spaces: near", "track.finger_spaces"},
                       Bad{"epsilon_m: 0.030", "epsilon_m: 0.5", "track.epsilon_m"},
                       Bad{"finger_position: pixel_mean", "finger_position: median", "track.finger_position"},
                       Bad{"arm_pose: at_exposure", "arm_pose: later", "track.arm_pose"},
                       Bad{"epsilon_m: 0.030", "epsilon_m: -0.01", "track.epsilon_m"},
                       Bad{"[-0.10, 0.0, 0.65]", "[-0.10, 9.0, 0.65]", "camera.pan_axis_in_base_m"},
                       Bad{"elbow_preference: true", "elbow_preference: perhaps", "arm.elbow_preference"},
                       Bad{"home: facing_placement", "home: facing_placement\n  extra: 1", "camera.extra"}}) {
    vsgrasp::test::TempDir dir;
    std::string bad = yaml;
    bad.replace(bad.find(b.from), std::strlen(b.from), b.to);
    std::ofstream(dir / "p.yaml") << bad;
    EXPECT_ERROR_MENTIONS(loadMethodProfile(dir / "p.yaml", kConfigs), b.field);
    EXPECT_ERROR_MENTIONS(loadMethodProfile(dir / "p.yaml", kConfigs), "p.yaml");
  }
  EXPECT_ERROR_MENTIONS(loadMethodProfile("nosuch", kConfigs), "unknown profile 'nosuch' (known: paper, vsgrasp");
  EXPECT_ERROR_MENTIONS(loadMethodProfile("/nowhere/p.yaml", kConfigs), "/nowhere/p.yaml");
}

TEST(ApproachPlan, CorrectedWhileMovingGoesFromThePreGraspStopToTheGraspInOneMove) {
  const GraspConfig c = whileMovingConfig();
  ASSERT_GT(c.pre_grasp_distance_m, c.stop_spacing_m) << "the test needs stops between in our plan";
  ApproachPlan plan(approachPlanParams(c, makeVisualServo(c, true).stopsAlongApproach()), robot().gripper);
  plan.plan({0.6, 0.1, 0.1}, bottle());
  ASSERT_EQ(plan.waypoints().size(), 3u) << "above the pre-grasp stop, at it, the grasp";
  EXPECT_NEAR((plan.waypoints()[1].translation() - plan.waypoints()[2].translation()).norm(), c.pre_grasp_distance_m,
              1e-12);
}

TEST(VisualServo, WhileMovingCorrectsWhileMovingAndWaitsOnUncertainty) {
  const GraspConfig c = whileMovingConfig();
  VisualServo s = makeVisualServo(c, true);
  s.reset();
  // Moving towards the stop; the track sees the gripper 5 cm off the controller's estimate in y.
  const Eigen::Vector3d offset(0, 0.05, 0);
  ServoInput in = movingWithAnOffset(offset);
  EXPECT_EQ(s.step(in).action, ServoAction::None) << "the filter's first frame: no time has passed";
  const double dt = 1.0 / 30, alpha = 1 - std::exp(-dt / servoLawParam("while_moving", "time_constant_s"));
  in.t_s += dt;
  ServoCommand cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo) << "no settle frames, no rest needed";
  const Eigen::Vector3d step = alpha * offset;
  EXPECT_TRUE(cmd.pose.translation().isApprox(in.stop_pose.translation() + step, 1e-12))
      << cmd.pose.translation().transpose();
  s.answer(MoveResult::taken());
  // The same view a frame later: the correction grows by alpha of what is left of the seen offset.
  in.commanded_pose = cmd.pose;
  in.t_s += dt;
  cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo);
  EXPECT_TRUE(cmd.pose.translation().isApprox(in.stop_pose.translation() + step + alpha * (offset - step), 1e-12));
  s.answer(MoveResult::taken());
  // Converged (the seen error is the correction): nothing new to send.
  in.nominal = in.gripper + (cmd.pose.translation() - in.stop_pose.translation());
  in.commanded_pose = cmd.pose;
  EXPECT_EQ(s.step(in).action, ServoAction::None);
  // Uncertain while moving: stop and wait; confident again, the request goes out again although unchanged.
  in.confident = false;
  EXPECT_EQ(s.step(in).action, ServoAction::Stop);
  EXPECT_EQ(s.waits(), 1);
  in.confident = true, in.arm_moving = false;
  in.t_s += dt;
  cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo) << "after a stop";
  EXPECT_TRUE(cmd.pose.translation().isApprox(in.commanded_pose.translation(), 1e-12));
  s.answer(MoveResult::taken());
  // Within the stop's tolerance: on to the next one with the correction; at the last one: close.
  const Eigen::Vector3d correction = cmd.pose.translation() - in.stop_pose.translation();
  ServoInput there = in;
  there.gripper = there.target + Eigen::Vector3d(0.5 * c.waypoint_tolerance_m, 0, 0);
  there.arm_moving = true;
  cmd = s.step(there);
  ASSERT_EQ(cmd.action, ServoAction::NextStop);
  EXPECT_TRUE(cmd.correction.isApprox(correction, 1e-12));
  there.last_stop = true;
  there.previous_stop_pose = there.stop_pose;  // nothing left to lead
  there.gripper = there.target + Eigen::Vector3d(0.5 * c.tolerance_m, 0, 0);
  EXPECT_EQ(s.step(there).action, ServoAction::Close);
}

TEST(VisualServo, WhileMovingGoesOnToTheNextStopWithWhatTheArmTookWhenItRefusesTheRest) {
  // The paper's servo at a stop before the last; the track sees the gripper 4 cm off the
  // estimate. The arm takes the first request, then refuses the next one reach_attempts times
  // (out of reach). Without giving up here it would stand at this stop until the timeout.
  const GraspConfig c = whileMovingConfig();
  VisualServo s = makeVisualServo(c, true);
  s.reset();
  const Eigen::Vector3d offset(-0.04, 0, 0);
  ServoInput in = at({0.40, 0.0, 0.15}, {0.60, 0, 0.1});
  in.nominal = in.gripper + offset;
  in.stop_pose.translation() = in.target;
  in.commanded_pose = in.stop_pose;
  const double dt = 1.0 / 30;
  in.t_s = 1.0;
  ASSERT_EQ(s.step(in).action, ServoAction::None);
  in.t_s += dt;
  ServoCommand cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo);
  const Eigen::Vector3d taken = cmd.pose.translation() - in.stop_pose.translation();
  ASSERT_GT(taken.norm(), 0.0);
  s.answer(MoveResult::taken());
  in.commanded_pose = cmd.pose;
  in.t_s += dt;
  ASSERT_EQ(s.step(in).action, ServoAction::MoveTo);
  for (int k = 1; k < c.reach_attempts; ++k)
    ASSERT_EQ(s.answer(kArmRefuses).action, ServoAction::MoveTo) << "attempt " << k;
  ASSERT_EQ(s.answer(kArmRefuses).action, ServoAction::None) << "after reach_attempts tries";
  in.arm_moving = true;  // still on its way to this stop: no new request, and no corner cut to the next
  for (int k = 0; k < 3; ++k) {
    in.t_s += dt;
    ASSERT_EQ(s.step(in).action, ServoAction::None);
  }
  in.arm_moving = false;  // there, as far as it could go
  in.t_s += dt;
  cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::NextStop) << "the error is far beyond the stop's tolerance, yet on to the next";
  EXPECT_TRUE(cmd.correction.isApprox(taken, 1e-12)) << cmd.correction.transpose() << " vs " << taken.transpose();
  // The next stop starts afresh: its first refused request does not skip it.
  in.t_s += dt;
  ASSERT_EQ(s.step(in).action, ServoAction::MoveTo);
  // At the last stop there is nothing to go on to: the next frame tries again.
  in.last_stop = true;
  in.previous_stop_pose = in.stop_pose;
  for (int k = 0; k < c.reach_attempts; ++k) s.answer(kArmRefuses);
  in.t_s += dt;
  EXPECT_EQ(s.step(in).action, ServoAction::MoveTo);
}

TEST(VisualServo, WhileMovingRequestConvergesOnALaggingArm) {
  // A lagging arm: every frame its estimate covers only 10 % of the way to the request,
  // and the real gripper is 3 cm off that estimate. A law that adds gain * (target - seen)
  // every frame, before the arm has answered the last request, would pile corrections up
  // (the request runs away); the paper's request follows the offset (estimate - seen), which
  // the lag does not change, so it settles at the target plus the offset.
  const GraspConfig c = whileMovingConfig();
  VisualServo s = makeVisualServo(c, true);
  s.reset();
  const Eigen::Vector3d offset(0.01, -0.03, 0.005);  // estimate minus the real gripper
  ServoInput in = at({0.45, 0.0, 0.15}, {0.60, 0.0, 0.10});
  in.last_stop = true;
  in.arm_moving = true;
  in.stop_pose.translation() = in.target;
  in.previous_stop_pose = in.stop_pose;  // no lead: the law alone
  in.commanded_pose = in.stop_pose;
  Eigen::Vector3d nominal = in.gripper + offset;
  double largest_m = 0;
  for (int frame = 0; frame < 400; ++frame) {
    in.nominal = nominal, in.gripper = nominal - offset, in.t_s = frame / 30.0;
    const ServoCommand cmd = s.step(in);
    if (cmd.action == ServoAction::Close) break;
    if (cmd.action == ServoAction::MoveTo) in.commanded_pose = cmd.pose, s.answer(MoveResult::taken());
    const Eigen::Vector3d request = in.commanded_pose.translation();
    largest_m = std::max(largest_m, (request - in.target).norm());
    nominal += 0.1 * (request - nominal);
  }
  EXPECT_TRUE(in.commanded_pose.translation().isApprox(in.target + offset, 1e-2))
      << in.commanded_pose.translation().transpose();
  EXPECT_LE(largest_m, offset.norm() + servoLawParam("while_moving", "resend_threshold_m"))
      << "the request overshot the offset: corrections piled up";
  EXPECT_LE((in.gripper - in.target).norm(), c.tolerance_m + 0.1 * offset.norm());
}

TEST(VisualServo, WhileMovingCorrectionFiltersTheSeenOffsetAndSendsSmallResidualsOnceTheyAddUp) {
  // At rest 4 mm off: each 30 Hz frame's step (alpha * 4 mm, about 0.26 mm) is below the resend
  // threshold, yet the request must go out once the filtered correction has moved by more than
  // it, and after one time constant the correction covers 1 - 1/e of the offset.
  const GraspConfig c = whileMovingConfig();
  ASSERT_LT((1 - std::exp(-1.0 / 30 / servoLawParam("while_moving", "time_constant_s"))) * 0.004,
            servoLawParam("while_moving", "resend_threshold_m"))
      << "the test needs sub-threshold steps";
  VisualServo s = makeVisualServo(c, true);
  s.reset();
  const Eigen::Vector3d offset(0.004, 0, 0);  // estimate minus the real gripper
  ServoInput in = at({0.50, 0.0, 0.1}, {0.60, 0.0, 0.1});
  in.last_stop = true;
  in.stop_pose.translation() = Eigen::Vector3d(0.58, 0, 0.1);
  in.previous_stop_pose = in.stop_pose;  // no lead: the filter alone
  in.commanded_pose = in.stop_pose;
  in.nominal = in.gripper + offset;
  int sent = 0;
  for (int frame = 0; frame <= 15; ++frame) {  // 0.5 s
    in.t_s = frame / 30.0;
    const ServoCommand cmd = s.step(in);
    if (cmd.action == ServoAction::MoveTo) in.commanded_pose = cmd.pose, s.answer(MoveResult::taken()), ++sent;
  }
  EXPECT_GE(sent, 1) << "a residual below the resend threshold per frame was never corrected";
  const double expected = (1 - std::exp(-0.5 / servoLawParam("while_moving", "time_constant_s"))) * offset.norm();
  const double corrected = (in.commanded_pose.translation() - in.stop_pose.translation()).x();
  EXPECT_NEAR(corrected, expected, servoLawParam("while_moving", "resend_threshold_m") + 1e-9) << "after 0.5 s";
}

TEST(VisualServo, WhileMovingLeadsTheArmToTheLastStopAtTheApproachSpeedAndWaitsWithIt) {
  const GraspConfig c = whileMovingConfig();
  ASSERT_GT(servoLawParam("while_moving", "approach_speed_m_s"), 0);
  VisualServo s = makeVisualServo(c, true);
  s.reset();
  EXPECT_TRUE(s.leadsTheLastStop());
  ServoInput in = at({0.46, 0.0, 0.1}, {0.60, 0.0, 0.1});  // the gripper stays behind: no Close
  in.last_stop = true;
  in.previous_stop_pose.translation() = Eigen::Vector3d(0.46, 0, 0.1);
  in.stop_pose.translation() = Eigen::Vector3d(0.58, 0, 0.1);
  in.commanded_pose = in.previous_stop_pose;
  in.nominal = in.gripper;  // no seen offset: the request is the lead alone
  const double dt = 1.0 / 30;
  auto requested_x = [&](int frames, bool confident) {
    for (int k = 0; k < frames; ++k) {
      in.t_s += dt, in.confident = confident;
      const ServoCommand cmd = s.step(in);
      if (cmd.action == ServoAction::MoveTo) in.commanded_pose = cmd.pose, s.answer(MoveResult::taken());
    }
    return in.commanded_pose.translation().x();
  };
  in.t_s = 1.0;
  requested_x(1, true);  // the first frame: no time step yet
  EXPECT_NEAR(requested_x(15, true), 0.46 + 0.5 * servoLawParam("while_moving", "approach_speed_m_s"),
              servoLawParam("while_moving", "resend_threshold_m") + 1e-9)
      << "after 0.5 s";
  const double before_wait = in.commanded_pose.translation().x();
  requested_x(30, false);
  EXPECT_DOUBLE_EQ(in.commanded_pose.translation().x(), before_wait) << "the lead went on while the servo waited";
  EXPECT_NEAR(requested_x(15, true), 0.46 + 1.0 * servoLawParam("while_moving", "approach_speed_m_s"),
              servoLawParam("while_moving", "resend_threshold_m") +
                  2 * servoLawParam("while_moving", "approach_speed_m_s") * dt);
  EXPECT_NEAR(requested_x(90, true), 0.58, 1e-9) << "the lead ends at the stop";
  // Within tolerance of the grasp while the request still leads there: no closing yet (it
  // would grasp short along the fingers); once the request is the grasp pose: close.
  s.reset();
  in.commanded_pose = in.previous_stop_pose;
  in.gripper = in.target, in.nominal = in.gripper;
  in.t_s = 10.0;
  int frames_to_close = 0;
  for (ServoCommand cmd; cmd.action != ServoAction::Close && frames_to_close < 200; ++frames_to_close) {
    in.t_s += dt;
    cmd = s.step(in);
    if (cmd.action == ServoAction::MoveTo) in.commanded_pose = cmd.pose, s.answer(MoveResult::taken());
  }
  EXPECT_NEAR(frames_to_close * dt, 0.12 / servoLawParam("while_moving", "approach_speed_m_s"), 2 * dt)
      << "closed before the lead reached the grasp";
  vsgrasp::test::TempDir dir;  // servo.while_moving.approach_speed_m_s 0: the grasp pose at once
  std::string yaml = slurp(kConfigs + "/grasp.yaml");
  yaml.replace(yaml.find("approach_speed_m_s: 0.08"), std::strlen("approach_speed_m_s: 0.08"), "approach_speed_m_s: 0");
  std::ofstream(dir / "grasp.yaml") << yaml;
  GraspConfig at_once = loadGraspConfig(dir / "grasp.yaml");
  at_once.servo_law = c.servo_law;
  EXPECT_FALSE(makeVisualServo(at_once, true).leadsTheLastStop());
}

namespace {
// Both fingers rendered at `truth`, seen from a camera above the arm's base.
RgbdFrame fingersAt(const Eigen::Isometry3d& truth, const GripperGeometry& g, double stamp_s) {
  SyntheticScene scene;
  ScenePlane table{{0, 0, -0.05}, {0, 0, 1}, {}};
  table.material.bgr = {120, 150, 180};
  scene.planes.push_back(table);
  for (double s : {-1.0, 1.0}) {
    SceneBox b;
    b.pose = truth * Eigen::Translation3d(s * (g.max_opening_m + g.finger_width_m) / 2, 0, -g.finger_length_m / 2);
    b.half_extents = {g.finger_width_m / 2, g.finger_thickness_m / 2, g.finger_length_m / 2};
    b.material.bgr = {10, 10, 10};
    scene.boxes.push_back(b);
  }
  const Eigen::Isometry3d T = lookAt({-0.07, 0, 0.74}, {0.55, 0, -0.05});
  RgbdFrame f = scene.render(defaultSyntheticIntrinsics(), T);
  f.T_base_camera = T, f.pose_known = true, f.stamp_s = stamp_s;
  return f;
}
}  // namespace

// The paper's law: every confident frame, moving or not, request += gain x (target - where
// the seen gripper lands under the request); no filter in time, no lead, no clipping.
TEST(VisualServo, PaperProportionalCorrectsByGainOfTheSeenErrorEveryConfidentFrame) {
  const GraspConfig c = paperConfig();
  ASSERT_EQ(c.servo_law, "paper_proportional");
  const double gain = servoLawParam("paper_proportional", "gain");
  VisualServo s = makeVisualServo(c, true);
  EXPECT_FALSE(s.stopsAlongApproach()) << "no waypoints between the pre-grasp stop and the grasp";
  EXPECT_FALSE(s.leadsTheLastStop()) << "no lead";
  s.reset();
  // Moving towards the stop; the track sees the gripper 5 cm off the controller's estimate in y.
  const Eigen::Vector3d offset(0, 0.05, 0);
  ServoInput in = movingWithAnOffset(offset);
  ServoCommand cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo) << "the first confident frame acts: no filter in time";
  EXPECT_TRUE(cmd.pose.translation().isApprox(in.stop_pose.translation() + gain * offset, 1e-12))
      << cmd.pose.translation().transpose() << ": the 10 cm still to go are not added";
  s.answer(MoveResult::taken());
  // A frame later, the same view: gain of what is left, whatever the time step.
  in.commanded_pose = cmd.pose;
  in.t_s += 0.5;
  cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo);
  const Eigen::Vector3d after_two = gain * offset + gain * (1 - gain) * offset;
  EXPECT_TRUE(cmd.pose.translation().isApprox(in.stop_pose.translation() + after_two, 1e-12));
  s.answer(MoveResult::taken());
  // A large offset is not clipped to servo.max_correction_m.
  VisualServo big = makeVisualServo(c, true);
  big.reset();
  ServoInput far = in;
  far.commanded_pose = far.stop_pose;
  far.nominal = far.gripper + Eigen::Vector3d(0, 0.5, 0);
  ASSERT_GT(gain * 0.5, c.max_correction_m);
  cmd = big.step(far);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo);
  EXPECT_NEAR((cmd.pose.translation() - far.stop_pose.translation()).norm(), gain * 0.5, 1e-12);
  // Uncertain while moving: the block stops the arm; confident again, the request goes out again.
  in.commanded_pose = cmd.pose = Eigen::Isometry3d(Eigen::Translation3d(in.stop_pose.translation() + after_two));
  in.confident = false;
  EXPECT_EQ(s.step(in).action, ServoAction::Stop);
  in.confident = true;
  in.nominal = in.gripper + after_two;  // converged: the seen offset is the correction
  EXPECT_EQ(s.step(in).action, ServoAction::MoveTo) << "after a stop, although unchanged";
  s.answer(MoveResult::taken());
  EXPECT_EQ(s.step(in).action, ServoAction::None) << "unchanged: not sent again";
}

TEST(VisualServo, PaperProportionalAtRestIsLookAndMoveAndClosesWithinTolerance) {
  const GraspConfig c = paperConfig();
  const double gain = servoLawParam("paper_proportional", "gain");
  VisualServo s = makeVisualServo(c, true);
  s.reset();
  // At rest where it was sent (the estimate is the request), seen 3 cm short in x.
  ServoInput in = at({0.57, 0.0, 0.1}, {0.60, 0, 0.1}, /*last=*/true);
  in.nominal = in.target;
  in.stop_pose.translation() = in.target;
  in.commanded_pose = in.stop_pose;
  ServoCommand cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo);
  EXPECT_TRUE(cmd.step.isApprox(gain * (in.target - in.gripper), 1e-12)) << cmd.step.transpose();
  s.answer(MoveResult::taken());
  // Refused: dropped, and tried again on the next frame.
  in.commanded_pose = cmd.pose;
  in.nominal = in.target + cmd.step;
  in.gripper = in.nominal - Eigen::Vector3d(0.03, 0, 0);
  cmd = s.step(in);
  ASSERT_EQ(cmd.action, ServoAction::MoveTo);
  for (int k = 0; k < c.reach_attempts && cmd.action == ServoAction::MoveTo; ++k) cmd = s.answer(kArmRefuses);
  EXPECT_EQ(cmd.action, ServoAction::None);
  EXPECT_EQ(s.step(in).action, ServoAction::MoveTo) << "the next frame tries again";
  s.answer(MoveResult::taken());
  // Within the tolerance: close at the last stop, on to the next one before it.
  ServoInput there = in;
  there.gripper = there.target + Eigen::Vector3d(0.5 * c.tolerance_m, 0, 0);
  there.arm_moving = true;
  EXPECT_NE(s.step(there).action, ServoAction::Close) << "passing through the grasp pose is not arriving";
  there.arm_moving = false;
  EXPECT_EQ(s.step(there).action, ServoAction::Close);
  s.reset();
  there.last_stop = false;
  there.arm_moving = true;  // the stops before the last are passed moving
  there.gripper = there.target + Eigen::Vector3d(0.5 * c.waypoint_tolerance_m, 0, 0);
  EXPECT_EQ(s.step(there).action, ServoAction::NextStop);
}

TEST(GripperTrack, PaperPlacesTheFingerSpacesAtTheEstimateNotShiftedByTheTrackedOffset) {
  const RobotModel rm = robot();
  const GripperTrackerParams p = loadGripperTrackerParams(kConfigs + "/perception.yaml");
  const Eigen::Isometry3d estimate = vsgrasp::test::sideGrasp({0.45, -0.05, 0.12});
  Eigen::Isometry3d truth = estimate;
  truth.translation() += Eigen::Vector3d(0.02, -0.015, 0.01);  // within epsilon of the estimate
  const Eigen::Vector3d offset = truth.translation() - estimate.translation();
  for (bool paper : {false, true}) {
    const GraspConfig c = paper ? paperConfig() : config();
    GripperTrack track(p, rm.gripper, gripperTrackParams(c));
    track.reset();
    track.start(estimate * graspCentreInGripper(rm.gripper), 0.0, 0.0);
    TrackInput in;
    in.estimated_pose = estimate, in.opening_m = rm.gripper.max_opening_m;
    TrackOutput o;
    for (int k = 1; k <= 40; ++k) {
      in.t_s = k / 30.0;
      o = track.update(fingersAt(truth, rm.gripper, in.t_s), in);
    }
    ASSERT_TRUE(o.acquired && o.confident) << (paper ? "paper" : "vsgrasp") << ": " << o.failure;
    EXPECT_LT((o.position - truth * graspCentreInGripper(rm.gripper)).norm(), 0.01);
    const Eigen::Vector3d shift = o.believed.translation() - estimate.translation();
    if (paper)
      EXPECT_TRUE(shift.isZero(0)) << "E1/E2 at the controller's estimate: " << shift.transpose();
    else
      EXPECT_LT((shift - offset).norm(), 0.01) << "E1/E2 shifted by the tracked offset: " << shift.transpose();
  }
}

TEST(GripperTrack, PaperKeepsTheSearchMarginAtEpsilon) {
  const GraspConfig c = paperConfig();
  const RobotModel rm = robot();
  const GripperTrackerParams p = loadGripperTrackerParams(kConfigs + "/perception.yaml");
  ASSERT_GT(p.search_growth_m_s, 0) << "the test needs a growing margin in our method";
  GripperTrack track(p, rm.gripper, gripperTrackParams(c));
  track.reset();
  const Eigen::Isometry3d pose = vsgrasp::test::sideGrasp({0.55, 0.0, 0.1});
  track.start(pose * graspCentreInGripper(rm.gripper), 100.0, 0.0);
  RgbdFrame f = makeEmptyFrame(smallCamera());  // nothing to see
  f.pose_known = true;
  f.T_base_camera = cameraPoseInBase(rm.pan_tilt, 0, 0.5);
  TrackInput in;
  in.estimated_pose = pose, in.opening_m = rm.gripper.max_opening_m;
  for (double t = 0.5; t < 5.0; t += 0.5) {
    f.stamp_s = 100.0 + t, in.t_s = t;
    EXPECT_EQ(track.update(f, in).margin_m, rm.gripper.max_error_m) << "t = " << t;
  }
  EXPECT_EQ(track.searchMargin(60.0), rm.gripper.max_error_m);
}
