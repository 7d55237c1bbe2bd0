#pragma once
// The referee of a simulated trial: the simulation's observations handed to the
// task's GraspJudge (grasp/grasp_judge.h), with the world's rules.
#include <Eigen/Geometry>
#include <string>

#include "vsgrasp/grasp/grasp_judge.h"
#include "vsgrasp/grasp/grasp_task.h"

namespace vsgrasp {

class SimCell;

// The simulation's side of the judge: before every physics step (not once per camera
// frame: a brief touch between two frames counts) and at each control step it reads
// the object's pose and its contacts from MuJoCo and hands them to a GraspJudge, whose
// rules are the world's (configs/worlds/NAME.yaml `judge`). The gripper is the "hand"
// body and everything below it (palm, fingers); the arm is every other body of the
// arm's tree.
class SimReferee : public GraspReferee {
 public:
  // `judge`: the world's rules (loadWorldJudge).
  SimReferee(SimCell& cell, const std::string& object, const JudgeParams& judge);
  ~SimReferee() override;
  SimReferee(const SimReferee&) = delete;
  SimReferee& operator=(const SimReferee&) = delete;
  void onPhase(Phase p) override { judge_.onPhase(p); }
  void onFrame() override;
  bool touchedBeforeClosing() const override { return judge_.touchedBeforeClosing(); }
  bool objectKnockedOver() const override { return judge_.objectKnockedOver(); }
  bool heldByBothFingers() const override { return judge_.heldByBothFingers(); }
  double objectRise_m() const override { return judge_.objectRise_m(); }
  bool objectLifted(double success_height_m) const override { return judge_.objectLifted(success_height_m); }
  Eigen::Vector3d objectPosition() const;  // body origin (the base of its axis), base frame
  const std::string& firstTouch() const { return judge_.firstTouch(); }  // "body at t s", empty if none
  const GraspJudge& judge() const { return judge_; }

 private:
  JudgeObservation observe() const;
  SimCell& cell_;
  GraspJudge judge_;
  int body_, left_, right_, hand_, arm_root_, hook_;
};

// A world's judge rules (configs/worlds/NAME.yaml `judge`; `world` a name or a
// path, as loadSimConfig). Throws vsgrasp::Error naming file and field.
JudgeParams loadWorldJudge(const std::string& config_dir, const std::string& world);

}  // namespace vsgrasp
