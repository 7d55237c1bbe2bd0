#pragma once
// The robot's side of the bridge's topics (configs/ros.yaml): what a robot's ROS
// drivers publish and obey, for `vsgrasp ros-sim` (the simulated robot as a ROS
// node) and the bridge's tests. No ROS type here.
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vsgrasp/clouds/rgbd_frame.h"
#include "vsgrasp/ros/ros_bridge.h"

namespace vsgrasp {

struct RosArmReport {
  double stamp_s = 0;
  std::vector<double> joints;  // rad, in RosArmTopics::joint_names' order
  std::vector<double> joint_velocities;
  Eigen::Isometry3d estimated_pose = Eigen::Isometry3d::Identity();  // the controller's estimate of G
  bool moving = false;
};

class RosRobotSide {
 public:
  // `node_name` must differ from the bridge's. Throws naming ROS_MASTER_URI when no master answers.
  RosRobotSide(const RosBridgeConfig& c, const std::string& node_name, double master_timeout_s = 2.0);
  ~RosRobotSide();
  RosRobotSide(const RosRobotSide&) = delete;
  RosRobotSide& operator=(const RosRobotSide&) = delete;

  // Commands from the bridge, handled inside spin(). on_pose returns the answer on the
  // ack topic ("ok", "out_of_reach: ...", "error: ...").
  std::function<std::string(const Eigen::Isometry3d&)> on_pose;
  std::function<void(double opening_m)> on_gripper;
  std::function<void()> on_stop;
  std::function<void(double pan_rad, double tilt_rad)> on_pan_tilt;  // once both axes' commands arrived

  // The simulated time on /clock (for nodes with /use_sim_time true).
  void publishClock(double t_s);
  // tf base -> camera at the frame's stamp, then the frame (images + camera_info, or a cloud).
  void publishFrame(const RgbdFrame& f, const Eigen::Isometry3d& T_base_camera);
  void publishArm(const RosArmReport& a);
  void publishPanTilt(double stamp_s, double pan_rad, double tilt_rad);
  void publishReferee(const RosRefereeState& r);
  // Shuts the camera's publishers down, as a camera driver that died.
  void stopCamera();
  // camera_info only with frames stamped `delay_s` or more after the first frame
  // (a driver whose CameraInfo comes late); infinity: never (a cloud without one).
  void setCameraInfoDelay(double delay_s);

  long commandsReceived() const;                  // every command message so far
  std::optional<RosTaskState> lastState() const;  // the bridge's last state message
  std::optional<std::string> outcome() const;     // the bridge's outcome, once published
  double lastStopWall_s() const;                  // steady clock (s) of the last stop command, -1: none
  // Handles arrived messages for up to `seconds` (wall); returns at once after one when `seconds` is 0.
  void spin(double seconds);
  // Whether the bridge's subscribers and publishers are connected (subscribers to our camera, us to its state).
  bool bridgeConnected() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

double steadyNow_s();

}  // namespace vsgrasp
