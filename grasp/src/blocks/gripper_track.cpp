#include "vsgrasp/grasp/blocks/gripper_track.h"

#include "vsgrasp/clouds/organized_cloud.h"

namespace vsgrasp {

GripperTrack::GripperTrack(const GripperTrackerParams& p, const GripperGeometry& g, const GripperTrackParams& c)
    : detector_(withFingerPosition(p, c), g), kalman_(p), c_(c), centre_(graspCentreInGripper(g)) {}

GripperTrackerParams GripperTrack::withFingerPosition(GripperTrackerParams p, const GripperTrackParams& c) {
  p.correct_seen_faces = !c.finger_position_pixel_mean;
  return p;
}

void GripperTrack::reset() {
  offset_.setZero();
  last_seen_s_ = 0;
  acquired_ = debug_written_ = lost_debug_written_ = false;
}

void GripperTrack::start(const Eigen::Vector3d& grasp_centre, double stamp_s, double t_s) {
  kalman_.reset(grasp_centre, stamp_s);
  last_seen_s_ = t_s;
}

double GripperTrack::searchMargin(double t_s) const {
  if (c_.constant_search_margin) return detector_.searchMargin(0);  // epsilon
  return detector_.searchMargin(t_s - last_seen_s_ - c_.unseen_before_search_s);
}

TrackOutput GripperTrack::update(const RgbdFrame& f, const TrackInput& in) {
  const Eigen::Vector3d nominal = in.estimated_pose * centre_;
  const auto cloud = frameToCloud(f);
  // The offset is learnt while the track is good, and kept through a loss.
  if (!c_.finger_spaces_at_estimate && kalman_.uncertainty_m() < c_.max_uncertainty_m)
    offset_ = kalman_.position() - nominal;
  TrackOutput out;
  out.believed = in.estimated_pose;
  out.believed.translation() += offset_;
  // Debug images of the first detection and of the first loss of the track.
  const bool want_debug = in.debug_wanted && (!debug_written_ || (acquired_ && !lost_debug_written_));
  out.margin_m = searchMargin(in.t_s);
  const GripperObservation o = detector_.detect(cloud, f.intrinsics, f.T_base_camera.inverse() * out.believed,
                                                in.opening_m, want_debug ? &out.debug : nullptr, out.margin_m);
  kalman_.predict(f.stamp_s);
  out.fingers_seen = int(o.fingers[0].detected) + int(o.fingers[1].detected);
  if (o.gripper_in_camera) {
    kalman_.update(f.T_base_camera * *o.gripper_in_camera);
    acquired_ = true;
    last_seen_s_ = in.t_s;
    if (want_debug && !debug_written_) debug_written_ = true, out.event = TrackEvent::FirstDetection;
  } else {
    if (want_debug && acquired_) lost_debug_written_ = true, out.event = TrackEvent::FirstLoss;
    kalman_.failure();
    out.failure = o.failure;
  }
  out.position = kalman_.position();
  out.covariance = kalman_.positionCovariance();
  out.confident = kalman_.uncertainty_m() <= c_.max_uncertainty_m;
  out.acquired = acquired_;
  out.perception_ms = o.time_ms;
  out.look_at = out.confident ? out.position : Eigen::Vector3d(nominal + offset_);
  return out;
}

}  // namespace vsgrasp
