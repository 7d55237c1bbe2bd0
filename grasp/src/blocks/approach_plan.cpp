#include "vsgrasp/grasp/blocks/approach_plan.h"

#include <algorithm>
#include <cmath>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/gripper_tracker.h"

namespace vsgrasp {

namespace {
// How far along the fingers the object's axis lies from the palm.
double graspDepth(double radius_m, double palm_clearance_m, const GripperGeometry& g) {
  return std::min(radius_m + palm_clearance_m, g.finger_length_m - 0.01);
}
}  // namespace

Eigen::Isometry3d graspPose(const Eigen::Vector3d& axis_point, double centre_z, double radius_m,
                            double palm_clearance_m, const GripperGeometry& g) {
  Eigen::Vector3d a(axis_point.x(), axis_point.y(), 0);  // approach: from the base towards the object
  if (a.norm() < 1e-6) throw Error("grasp: the object is on the arm's base axis; no approach direction");
  a.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(2) = -a;                                 // z_G from the fingertips back to the wrist
  T.linear().col(0) = Eigen::Vector3d::UnitZ().cross(a);  // x_G across the opening, horizontal
  T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
  // The object's axis lies grasp_depth along the fingers, at the grasp-centre height.
  const Eigen::Vector3d axis_at_height(axis_point.x(), axis_point.y(), centre_z);
  const double depth = graspDepth(radius_m, palm_clearance_m, g);
  T.translation() = axis_at_height - a * depth;
  return T;
}

ApproachPlan::ApproachPlan(const ApproachPlanParams& p, const GripperGeometry& g)
    : p_(p), g_(g), centre_(graspCentreInGripper(g)) {}

void ApproachPlan::plan(const Eigen::Vector3d& object, const ObjectSpec& spec) {
  // The axis point is at mid-height of the visible object: the table is h/2 below.
  const double base_z = object.z() - spec.height_m / 2;
  const double centre_z = base_z + p_.grasp_height_fraction * spec.height_m;
  const Eigen::Isometry3d grasp = graspPose(object, centre_z, spec.diameter_m / 2, p_.palm_clearance_m, g_);
  const Eigen::Vector3d back = grasp.linear().col(2);  // towards the wrist
  // Short moves between stops keep the arm's error nearly the same. Corrected while moving
  // (no stops along the approach), the arm goes from the pre-grasp stop to the grasp pose in one move.
  // Distances back from the grasp along the approach, from the pre-grasp stop to 0.
  std::vector<double> backs;
  double enclosing_m = -1;  // where the enclosing stretch begins (-1: no closer stops)
  const double pre = p_.pre_grasp_distance_m;
  const double radius = spec.diameter_m / 2;
  const double slack = (g_.width_m - g_.finger_width_m - spec.diameter_m) / 2;  // per side, fully open
  const double fine = p_.enclosing_spacing_per_slack * slack;
  if (p_.stops_along_approach && p_.enclosing_spacing_per_slack > 0 && slack > 0 && fine < p_.stop_spacing_m) {
    // The fingertips pass the object's near side f_l - depth + r before the grasp.
    enclosing_m = std::min(pre, g_.finger_length_m - graspDepth(radius, p_.palm_clearance_m, g_) + radius);
    const int coarse = pre > enclosing_m + 1e-9 ? int(std::ceil((pre - enclosing_m) / p_.stop_spacing_m - 1e-9)) : 0;
    for (int k = 0; k < coarse; ++k) backs.push_back(pre - (pre - enclosing_m) * k / coarse);
    const int close = std::max(1, int(std::ceil(enclosing_m / fine - 1e-9)));
    for (int k = 0; k <= close; ++k) backs.push_back(enclosing_m * (close - k) / close);
  } else {
    const int stops = p_.stops_along_approach ? std::max(1, int(std::ceil(pre / p_.stop_spacing_m))) : 1;
    for (int k = stops; k >= 0; --k) backs.push_back(pre * k / stops);
  }
  waypoints_.clear();
  across_tolerance_m_.clear();
  if (p_.pre_grasp_height_m > 0) {  // come from above: nothing is swept at table height
    // The arm moves in straight lines: from its start to this stop the hand must pass
    // over the object's top, not through a tall object's upper part.
    const double top_z = base_z + spec.height_m;
    const double above = p_.over_top_clearance_m > 0
                             ? std::max(p_.pre_grasp_height_m, top_z + p_.over_top_clearance_m - centre_z)
                             : p_.pre_grasp_height_m;
    Eigen::Isometry3d w = grasp;
    w.translation() += back * p_.pre_grasp_distance_m + Eigen::Vector3d(0, 0, above);
    waypoints_.push_back(w);
    across_tolerance_m_.push_back(0);
  }
  for (const double b : backs) {
    Eigen::Isometry3d w = grasp;
    w.translation() += back * b;
    waypoints_.push_back(w);
    across_tolerance_m_.push_back(enclosing_m >= 0 && b <= enclosing_m + 1e-9 ? p_.across_slack_fraction * slack : 0);
  }
  stop_ = 0;
}

void ApproachPlan::advance() {
  if (!last()) ++stop_;
}

bool ApproachPlan::skip() {
  if (last()) return false;
  Eigen::Isometry3d& w = waypoints_[stop_];
  const Eigen::Vector3d to_next = waypoints_[stop_ + 1].translation() - w.translation();
  const bool above_pre_grasp = p_.pre_grasp_height_m > 0 && stop_ == 0;  // plan() put that stop first
  if (above_pre_grasp || to_next.norm() <= p_.stop_spacing_m + 1e-9)
    ++stop_;
  else
    w.translation() += to_next.normalized() * p_.stop_spacing_m;
  return true;
}

}  // namespace vsgrasp
