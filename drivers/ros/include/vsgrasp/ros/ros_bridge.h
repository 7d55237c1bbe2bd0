#pragma once
// The ROS 1 bridge (vsgrasp_ros): the driver interfaces (RgbdCamera, Arm,
// PanTilt) and the grasp referee on ROS topics, for `vsgrasp ros`, and the
// task's outputs (markers for RViz, state, outcome, debug images).
// No ROS type in this header: roscpp stays in src/.
//
// One node, single-threaded: callbacks run only inside the drivers' calls
// (grab() waits for a frame, state() takes what has arrived), so a control
// step sees one consistent set of messages. Topics, frames and timeouts are
// configs/ros.yaml's (RosBridgeConfig); every stamp is the message's header
// stamp (the camera's clock), never the time of arrival.
#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/rgbd_camera.h"

namespace vsgrasp {

class ConfigNode;

struct RosCameraTopics {
  std::string input = "images";  // images (colour + depth + camera_info) or cloud (organised PointCloud2)
  std::string color_topic = "/camera/color/image_raw";
  std::string depth_topic = "/camera/aligned_depth_to_color/image_raw";
  std::string info_topic = "/camera/color/camera_info";
  std::string cloud_topic = "/camera/depth_registered/points";
  double timeout_s = 0.3;             // no complete frame for this long: grab() fails (the task stops the arm)
  double first_frame_timeout_s = 10;  // ... before the first frame (drivers starting)
  double tf_timeout_s = 0.05;         // wait for base -> camera at the frame's stamp
};

struct RosArmTopics {
  std::string name = "ros arm";
  std::string pose_command_topic = "/arm/command_pose";  // geometry_msgs/PoseStamped: gripper basis G in base_frame
  std::string joint_states_topic = "/arm/joint_states";  // sensor_msgs/JointState
  std::vector<std::string> joint_names;                  // the arm's joints, in order
  std::string pose_topic = "/arm/gripper_pose";  // geometry_msgs/PoseStamped: the controller's own estimate of G
  std::string status_topic = "/arm/status";      // actionlib_msgs/GoalStatusArray: moving while a goal is ACTIVE
  std::string ack_topic =
      "/arm/command_result";  // std_msgs/String: "ok" or "out_of_reach: ..." per pose command; "" = none
  double ack_timeout_s = 1.0;
  std::string gripper_command_topic = "/gripper/command";  // std_msgs/Float64: inner opening (m)
  std::string stop_topic = "/arm/stop";                    // std_msgs/Empty
  double state_timeout_s = 0.5;                            // no joint state (wall clock) for this long: a fault
};

struct RosPanTiltTopics {
  // topics: the mount's position controllers on ROS topics (below); dynamixel: the
  // Dynamixel X-series mount driven directly (DynamixelPanTilt, `dynamixel_config`).
  std::string driver = "topics";
  std::string dynamixel_config = "pan_tilt_dynamixel.yaml";  // relative: to the ROS config's folder
  std::string name = "ros pan-tilt";
  std::string pan_command_topic = "/pan_tilt/pan_position_controller/command";    // std_msgs/Float64, rad
  std::string tilt_command_topic = "/pan_tilt/tilt_position_controller/command";  // std_msgs/Float64, rad
  std::string joint_states_topic = "/pan_tilt/joint_states";                      // sensor_msgs/JointState
  std::string pan_joint = "pan", tilt_joint = "tilt";
  Eigen::Vector2d min_rad{-1.57, -0.5}, max_rad{1.57, 1.3};  // commands are clipped to these
  double state_timeout_s = 0.5;
};

struct RosBridgeConfig {
  std::string node_name = "vsgrasp";
  // Only the camera's topics, frames without a pose (no tf, no state sync): a live topic as a
  // frame source (registerRosFrameSource). Not a config file field.
  bool camera_only = false;
  std::string base_frame = "base";
  std::string camera_frame = "camera_color_optical_frame";  // tf frame of the camera's optical frame
  RosCameraTopics camera;
  RosArmTopics arm;
  RosPanTiltTopics pan_tilt;
  std::string referee_topic = "/vsgrasp/referee";  // diagnostic_msgs/DiagnosticArray, status "grasp_referee"
  // After a frame, wait at most this long for the arm's, pan-tilt's and referee's state
  // stamped at or after the frame's stamp (0: take what has arrived).
  double state_sync_s = 0.05;
  std::string markers_topic = "/vsgrasp/markers";      // visualization_msgs/MarkerArray
  std::string state_topic = "/vsgrasp/state";          // diagnostic_msgs/DiagnosticArray, one per control step
  std::string outcome_topic = "/vsgrasp/outcome";      // std_msgs/String, latched
  std::string debug_image_prefix = "/vsgrasp/debug/";  // sensor_msgs/Image per debug image name
};

RosBridgeConfig readRosBridgeConfig(const ConfigNode& root);
RosBridgeConfig loadRosBridgeConfig(const std::string& path);

// A marker for RViz, free of ROS types.
struct RosMarker {
  enum class Shape { Cube, Sphere, Cylinder, Arrow };
  std::string ns;
  int id = 0;
  Shape shape = Shape::Sphere;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();   // base frame
  Eigen::Vector3d scale = Eigen::Vector3d::Constant(0.01);  // m (full sizes)
  Eigen::Vector4f rgba{1, 1, 1, 1};
  bool remove = false;    // delete the marker ns/id
  double lifetime_s = 0;  // RViz drops it after this long (0: kept until replaced)
};

// What the task tells the world each step (also the lockstep of `vsgrasp ros-sim`).
struct RosTaskState {
  double stamp_s = 0;   // the frame the step answered
  std::string phase;    // detect, approach, close, lift, done
  std::string outcome;  // empty until the end
  std::string message;  // e.g. the error
  long commands = 0;    // commands published since the start (a lockstep peer waits for them)
  double step_ms = 0;   // the task's own time on the step (grab() returned -> this state): the rest is the bridge's
};

// The referee topic's status "grasp_referee": its values touched_before_closing,
// knocked_over, held_by_both_fingers (true/false) and object_rise_m (m).
struct RosRefereeState {
  bool received = false;
  double stamp_s = 0;
  bool touched_before_closing = false, knocked_over = false, held_by_both_fingers = false;
  double object_rise_m = 0;
};

class RosBridge {
 public:
  // ros::init (once per process) and the node's topics. Throws vsgrasp::Error naming
  // ROS_MASTER_URI when no master answers within `master_timeout_s`.
  explicit RosBridge(const RosBridgeConfig& c, double master_timeout_s = 2.0);
  ~RosBridge();
  RosBridge(const RosBridge&) = delete;
  RosBridge& operator=(const RosBridge&) = delete;

  RgbdCamera& camera();
  Arm& arm();
  PanTilt& panTilt();
  // The latest verdict inputs from the referee topic (a simulator, or an operator's tool);
  // `received` false until one arrived.
  RosRefereeState referee() const;

  void publishState(const RosTaskState& s);
  void publishOutcome(const std::string& outcome);
  void publishMarkers(const std::vector<RosMarker>& markers);
  void publishImage(const std::string& name, const cv::Mat& bgr_or_grey, double stamp_s);
  long commandsPublished() const;
  // Handles arrived messages for up to `seconds` (wall).
  void spinFor(double seconds);
  // Wall time (steady clock, s) when the last complete frame was received, and its stamp.
  double lastFrameWall_s() const;
  double lastFrameStamp_s() const;
  double lastGrabWall_s() const;  // steady clock (s) when grab() last returned a frame
  double rosNow_s() const;        // ROS time now: the frames' clock (/clock under /use_sim_time)

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Makes openFrameSource() open "ros:TOPIC" live topics: an organised PointCloud2 topic
// (camera_info beside it, <namespace>/camera_info) or COLOR_TOPIC,DEPTH_TOPIC[,INFO_TOPIC]
// (info default: the colour topic's <namespace>/camera_info). The master is
// ROS_MASTER_URI's; the stream ends when no frame came for 2 s after the first (before
// it, 10 s is an error naming the topics). Call once at start-up.
void registerRosFrameSource();

}  // namespace vsgrasp
