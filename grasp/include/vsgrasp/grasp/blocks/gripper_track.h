#pragma once
// GripperTrack: the gripper's grasp centre followed in the images (paper section VI,
// with our search extension).
//   in:    a frame with its camera pose, the controller's gripper pose estimate and
//          commanded opening, the task time, whether debug images are collected
//   out:   the tracked grasp centre (Kalman) and its covariance, whether it is
//          confident (uncertainty within max_uncertainty_m), whether the fingers were
//          ever seen, fingers seen this frame and why not, where the finger spaces
//          E1/E2 were placed, the point to look at, and a debug event (first
//          detection, first loss) with the detector's debug images
//   state: the Kalman filter, the tracked offset (track minus the controller's
//          estimate, kept while the track is good), when the fingers were last seen,
//          which debug events were given
// E1/E2 go where the controller believes the gripper is, shifted by the tracked
// offset: the model error is constant and the arm's error changes little between
// stops; without the offset a lost track could only be found again within epsilon
// of the controller's estimate, which a 40 mm model error alone exceeds. Unseen for
// more than unseen_before_search_s, the search margin grows (GripperDetector::searchMargin).
// The paper's switches (GripperTrackParams, from the method profile): finger_spaces_at_estimate keeps the offset zero
// (E1/E2 at the controller's estimate), constant_search_margin keeps the margin at epsilon.
#include <Eigen/Geometry>
#include <string>

#include "vsgrasp/clouds/rgbd_frame.h"
#include "vsgrasp/perception/gripper_tracker.h"

namespace vsgrasp {

struct GripperTrackParams {
  double max_uncertainty_m = 0;             // grasp.yaml servo.max_uncertainty_m: confident within this std
  double unseen_before_search_s = 0;        // grasp.yaml track.unseen_before_search_s
  bool finger_spaces_at_estimate = false;   // profile track.finger_spaces: at_estimate
  bool constant_search_margin = false;      // profile track.search_margin: constant
  bool finger_position_pixel_mean = false;  // profile track.finger_position: pixel_mean
};

struct TrackInput {
  double t_s = 0;                                                    // task time
  Eigen::Isometry3d estimated_pose = Eigen::Isometry3d::Identity();  // the controller's G in base
  double opening_m = 0;                                              // commanded inner opening
  bool debug_wanted = false;  // debug images are collected: give the first detection and loss
};

enum class TrackEvent { None, FirstDetection, FirstLoss };

struct TrackOutput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // base frame
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  bool confident = false;
  bool acquired = false;  // the fingers were seen at least once
  int fingers_seen = 0;
  std::string failure;  // why there is no measurement this frame
  double perception_ms = 0;
  double margin_m = 0;                                         // the finger spaces' margin this frame
  Eigen::Isometry3d believed = Eigen::Isometry3d::Identity();  // where E1/E2 were placed (G in base)
  Eigen::Vector3d look_at = Eigen::Vector3d::Zero();           // the track when confident, else estimate + last offset
  TrackEvent event = TrackEvent::None;
  GripperDebug debug;  // filled with an event
};

class GripperTrack {
 public:
  GripperTrack(const GripperTrackerParams& p, const GripperGeometry& g, const GripperTrackParams& c);
  // The detector's parameters with the profile's finger position (finger_position_pixel_mean).
  static GripperTrackerParams withFingerPosition(GripperTrackerParams p, const GripperTrackParams& c);
  void reset();  // a new task: nothing tracked, no offset, no debug events given
  // Starts the Kalman filter at the controller's grasp centre (the approach begins).
  void start(const Eigen::Vector3d& grasp_centre, double stamp_s, double t_s);
  TrackOutput update(const RgbdFrame& frame, const TrackInput& in);
  // The search margin a detection at task time t_s uses.
  double searchMargin(double t_s) const;
  double lastSeen_s() const { return last_seen_s_; }

 private:
  GripperDetector detector_;
  PointKalmanFilter kalman_;
  GripperTrackParams c_;
  Eigen::Vector3d centre_;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();
  double last_seen_s_ = 0;
  bool acquired_ = false, debug_written_ = false, lost_debug_written_ = false;
};

}  // namespace vsgrasp
