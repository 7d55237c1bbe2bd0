#pragma once
// ApproachPlan: the grasp pose of the located object and the stops on the way
// to it.
//   in:    the object's axis point (base frame, mid-height of the visible object)
//   out:   waypoints (gripper basis G in base): from above the pre-grasp stop (when
//          pre_grasp_height_m > 0; with over_top_clearance_m > 0 at least that far above the
//          object's top), then stops at most stop_spacing_m apart along the
//          approach (stops_along_approach false: none between the pre-grasp stop and the grasp),
//          closer in the enclosing stretch (enclosing_spacing_per_slack x the object's
//          slack across the opening), ending at the grasp pose; the current stop, its grasp
//          centre, and for a stop in the enclosing stretch the tolerance across the opening
//   state: the waypoints, their across tolerances and the index of the current stop
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/grasp/grasp_config.h"

namespace vsgrasp {

// grasp.yaml approach.* (and servo.across_slack_fraction); stops_along_approach from the servo law.
struct ApproachPlanParams {
  double pre_grasp_distance_m = 0, pre_grasp_height_m = 0, over_top_clearance_m = 0, palm_clearance_m = 0;
  double grasp_height_fraction = 0, stop_spacing_m = 0;
  // Where the fingers pass the object (the enclosing stretch), stops at most this many times
  // the object's slack across the opening apart (0: off), each with a tolerance across the
  // opening of across_slack_fraction of that slack.
  double enclosing_spacing_per_slack = 0, across_slack_fraction = 0;
  bool stops_along_approach = true;  // false: one move from the pre-grasp stop to the grasp (ServoLaw)
};

// The grasp orientation: approach horizontal, from the arm's base towards the
// object, perpendicular to its (vertical) axis; x_G horizontal across.
// The object's axis lies (radius + palm clearance) along the fingers, at most f_l - 1 cm.
Eigen::Isometry3d graspPose(const Eigen::Vector3d& object_axis_point, double grasp_centre_height_m, double radius_m,
                            double palm_clearance_m, const GripperGeometry& g);
inline Eigen::Isometry3d graspPose(const Eigen::Vector3d& object_axis_point, double grasp_centre_height_m,
                                   double radius_m, const GraspConfig& c, const GripperGeometry& g) {
  return graspPose(object_axis_point, grasp_centre_height_m, radius_m, c.palm_clearance_m, g);
}

class ApproachPlan {
 public:
  ApproachPlan(const ApproachPlanParams& p, const GripperGeometry& g);
  // Plans for an upright object whose visible mid-height axis point is `object`; the first stop is current.
  void plan(const Eigen::Vector3d& object, const ObjectSpec& spec);
  const std::vector<Eigen::Isometry3d>& waypoints() const { return waypoints_; }
  std::size_t stop() const { return stop_; }
  const Eigen::Isometry3d& current() const { return waypoints_.at(stop_); }
  const Eigen::Isometry3d& previous() const { return waypoints_.at(stop_ > 0 ? stop_ - 1 : 0); }  // the first: itself
  Eigen::Vector3d target() const { return current() * centre_; }  // the current stop's grasp centre
  bool last() const { return stop_ + 1 == waypoints_.size(); }
  // x_G of the grasp: across the opening (base frame).
  Eigen::Vector3d acrossAxis() const { return waypoints_.back().linear().col(0); }
  // The current stop's tolerance of the seen error across the opening (m); 0 = none (outside
  // the enclosing stretch, or enclosing_spacing_per_slack 0).
  double acrossTolerance_m() const { return across_tolerance_m_.at(stop_); }
  void advance();  // on to the next stop (not past the last)
  // The current stop is out of reach (near the base the farthest stops may be): the stop
  // above the pre-grasp stop is dropped; a stop farther than stop_spacing_m from the next
  // one moves that much towards it (one move from the pre-grasp stop to the grasp, the
  // paper's servo, has no stops between to fall back on); a nearer one is dropped.
  // False at the last one.
  bool skip();

 private:
  ApproachPlanParams p_;
  GripperGeometry g_;
  Eigen::Vector3d centre_;
  std::vector<Eigen::Isometry3d> waypoints_;
  std::vector<double> across_tolerance_m_;  // per waypoint
  std::size_t stop_ = 0;
};

}  // namespace vsgrasp
