#include "vsgrasp/ros/ros_bridge.h"

#include <actionlib_msgs/GoalStatusArray.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Empty.h>
#include <std_msgs/Float64.h>
#include <std_msgs/String.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <optional>

#include "pose_messages.h"
#include "ros_node.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/intrinsics_fit.h"
#include "vsgrasp/ros/ros_robot_side.h"  // steadyNow_s
#include "vsgrasp/rosbag/frame_messages.h"

namespace vsgrasp {

namespace {

double wallNow() { return steadyNow_s(); }

// The robot's clock, for timeouts: ROS time, which under /use_sim_time is /clock's (a
// simulated robot in lockstep: no robot time passes while it waits for us), else the
// steady clock.
double robotNow() { return ros::Time::isSimTime() ? ros::Time::now().toSec() : wallNow(); }

// A wait of `timeout_s` on the robot's clock, with a wall-clock backstop: a simulator that
// died stops its clock, and no wait may last for ever.
struct Deadline {
  explicit Deadline(double timeout_s) : timeout(timeout_s), robot0(robotNow()), wall0(wallNow()) {}
  bool passed() const { return robotNow() - robot0 > timeout || wallNow() - wall0 > std::max(timeout, kWallBackstopS); }
  double left() const { return std::max(0.0, timeout - (robotNow() - robot0)); }
  static constexpr double kWallBackstopS = 5.0;
  double timeout, robot0, wall0;
};

std::string stampText(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f s", s);
  return buf;
}

std::string topicName(const ConfigNode& n, const std::string& key, bool optional = false) {
  const std::string t = n.text(key);
  if (t.empty() && optional) return t;
  if (t.empty() || t.find(' ') != std::string::npos) n.fail(key, "'" + t + "' is not a topic name");
  return t;
}

}  // namespace

RosBridgeConfig readRosBridgeConfig(const ConfigNode& root) {
  RosBridgeConfig c;
  c.node_name = root.text("node_name");
  if (c.node_name.empty() || c.node_name.find('/') != std::string::npos) root.fail("node_name", "must be a plain name");
  c.base_frame = root.text("base_frame");
  c.camera_frame = root.text("camera_frame");
  if (c.base_frame.empty()) root.fail("base_frame", "must not be empty");
  if (c.camera_frame.empty()) root.fail("camera_frame", "must not be empty");
  const ConfigNode cam = root.child("camera");
  c.camera.input = cam.choice("input", {"images", "cloud"});
  c.camera.color_topic = topicName(cam, "color_topic");
  c.camera.depth_topic = topicName(cam, "depth_topic");
  c.camera.info_topic = topicName(cam, "info_topic");
  c.camera.cloud_topic = topicName(cam, "cloud_topic");
  c.camera.timeout_s = cam.number("timeout_s", 0.01, 10);
  c.camera.first_frame_timeout_s = cam.number("first_frame_timeout_s", 0.01, 600);
  c.camera.tf_timeout_s = cam.number("tf_timeout_s", 0, 1);
  cam.rejectUnknownKeys();
  const ConfigNode arm = root.child("arm");
  c.arm.name = arm.text("name");
  c.arm.pose_command_topic = topicName(arm, "pose_command_topic");
  c.arm.joint_states_topic = topicName(arm, "joint_states_topic");
  {
    // Names separated by commas or spaces (one YAML scalar).
    const std::string joined = arm.text("joint_names");
    std::string cur;
    for (char ch : joined + ",") {
      if (ch == ',' || ch == ' ') {
        if (!cur.empty()) c.arm.joint_names.push_back(cur), cur.clear();
      } else {
        cur += ch;
      }
    }
    if (c.arm.joint_names.empty()) arm.fail("joint_names", "names no joint");
  }
  c.arm.pose_topic = topicName(arm, "pose_topic");
  c.arm.status_topic = topicName(arm, "status_topic");
  c.arm.ack_topic = topicName(arm, "ack_topic", true);
  c.arm.ack_timeout_s = arm.number("ack_timeout_s", 0.01, 10);
  c.arm.gripper_command_topic = topicName(arm, "gripper_command_topic");
  c.arm.stop_topic = topicName(arm, "stop_topic");
  c.arm.state_timeout_s = arm.number("state_timeout_s", 0.01, 10);
  arm.rejectUnknownKeys();
  const ConfigNode pt = root.child("pan_tilt");
  c.pan_tilt.driver = pt.choice("driver", {"topics", "dynamixel"});
  c.pan_tilt.dynamixel_config = pt.text("dynamixel_config");
  if (c.pan_tilt.dynamixel_config.empty()) pt.fail("dynamixel_config", "must name a file");
  if (c.pan_tilt.dynamixel_config[0] != '/') {
    const auto slash = root.file().rfind('/');
    if (slash != std::string::npos)
      c.pan_tilt.dynamixel_config = root.file().substr(0, slash + 1) + c.pan_tilt.dynamixel_config;
  }
  c.pan_tilt.name = pt.text("name");
  c.pan_tilt.pan_command_topic = topicName(pt, "pan_command_topic");
  c.pan_tilt.tilt_command_topic = topicName(pt, "tilt_command_topic");
  c.pan_tilt.joint_states_topic = topicName(pt, "joint_states_topic");
  c.pan_tilt.pan_joint = pt.text("pan_joint");
  c.pan_tilt.tilt_joint = pt.text("tilt_joint");
  if (c.pan_tilt.pan_joint.empty() || c.pan_tilt.pan_joint == c.pan_tilt.tilt_joint)
    pt.fail("tilt_joint", "pan_joint and tilt_joint must be two different names");
  c.pan_tilt.min_rad = Eigen::Vector2d(pt.number("pan_min_rad", -M_PI, M_PI), pt.number("tilt_min_rad", -M_PI, M_PI));
  c.pan_tilt.max_rad = Eigen::Vector2d(pt.number("pan_max_rad", -M_PI, M_PI), pt.number("tilt_max_rad", -M_PI, M_PI));
  if (!(c.pan_tilt.max_rad.x() > c.pan_tilt.min_rad.x())) pt.fail("pan_max_rad", "must be > pan_min_rad");
  if (!(c.pan_tilt.max_rad.y() > c.pan_tilt.min_rad.y())) pt.fail("tilt_max_rad", "must be > tilt_min_rad");
  c.pan_tilt.state_timeout_s = pt.number("state_timeout_s", 0.01, 10);
  pt.rejectUnknownKeys();
  c.referee_topic = topicName(root, "referee_topic");
  c.state_sync_s = root.number("state_sync_s", 0, 1);
  c.markers_topic = topicName(root, "markers_topic");
  c.state_topic = topicName(root, "state_topic");
  c.outcome_topic = topicName(root, "outcome_topic");
  c.debug_image_prefix = topicName(root, "debug_image_prefix");
  root.rejectUnknownKeys();
  return c;
}

RosBridgeConfig loadRosBridgeConfig(const std::string& path) { return readRosBridgeConfig(ConfigNode::loadFile(path)); }

// ---------------------------------------------------------------------------

namespace {

struct StampedJoints {
  double stamp_s = -1, wall_s = -1;  // wall_s: when received, on the robot's clock (robotNow)
  std::vector<double> q, v;
};

}  // namespace

struct RosBridge::Impl {
  RosBridgeConfig c;
  ros::CallbackQueue queue;
  std::unique_ptr<ros::NodeHandle> nh;
  std::unique_ptr<tf2_ros::Buffer> tf;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener;
  std::vector<ros::Subscriber> subs;
  ros::Publisher pose_cmd, gripper_cmd, stop_cmd, pan_cmd, tilt_cmd, markers, state, outcome;
  std::map<std::string, ros::Publisher> images;
  long commands = 0;

  // Camera: colour and depth paired by exact stamp; the latest camera_info.
  std::deque<sensor_msgs::ImageConstPtr> colours, depths;
  sensor_msgs::CameraInfoConstPtr info;
  sensor_msgs::PointCloud2ConstPtr pending_cloud;  // arrived before any camera_info
  double pending_since_wall = -1;
  std::optional<PinholeIntrinsics> fitted;  // from the XYZ grid, while no camera_info has come
  std::optional<RgbdFrame> frame;           // complete, not yet grabbed
  double last_frame_wall = -1, last_frame_stamp = -1;
  double grabbed_stamp = -1e300;  // stamp of the last frame grab() returned
  double grab_wall = -1;          // ... and when it returned it (steady clock)
  std::string camera_error;       // a message that could not be made a frame

  StampedJoints arm_joints;
  std::optional<std::pair<double, Eigen::Isometry3d>> arm_pose;  // stamp, G
  double status_stamp = -1;
  bool arm_active = false;
  std::deque<std::string> acks;
  Eigen::Isometry3d commanded_pose = Eigen::Isometry3d::Identity();
  double commanded_opening = 0;

  StampedJoints pan_tilt;  // q = {pan, tilt}
  Eigen::Vector2d pt_commanded = Eigen::Vector2d::Zero();
  bool pt_commanded_set = false;

  RosRefereeState referee;

  class Camera : public RgbdCamera {
   public:
    explicit Camera(Impl& b) : b_(b) {}
    RgbdFrame grab() override { return b_.grab(); }
    std::string name() const override {
      return "ros " + (b_.c.camera.input == "cloud" ? b_.c.camera.cloud_topic : b_.c.camera.color_topic);
    }

   private:
    Impl& b_;
  };
  class ArmDriver : public Arm {
   public:
    explicit ArmDriver(Impl& b) : b_(b) {}
    std::string name() const override { return b_.c.arm.name; }
    int joints() const override { return int(b_.c.arm.joint_names.size()); }
    void commandJoints(const JointVector&) override {
      throw Error("joint commands are not supported by the pose-topic interface (" + b_.c.arm.pose_command_topic + ")");
    }
    void commandPose(const Eigen::Isometry3d& T) override { b_.commandPose(T); }
    void commandGripper(double opening_m) override {
      std_msgs::Float64 m;
      m.data = opening_m;
      b_.gripper_cmd.publish(m);
      b_.commanded_opening = opening_m;
      ++b_.commands;
    }
    void stop() override {
      b_.stop_cmd.publish(std_msgs::Empty());
      ++b_.commands;
    }
    ArmState state() const override {
      b_.awaitFirstState(b_.arm_state_seen, b_.c.arm.state_timeout_s,
                         [this] { return b_.arm_joints.stamp_s >= 0 && b_.arm_pose; });
      return b_.armState();
    }

   private:
    Impl& b_;
  };
  class PanTiltDriver : public PanTilt {
   public:
    explicit PanTiltDriver(Impl& b) : b_(b) {}
    std::string name() const override { return b_.c.pan_tilt.name; }
    void command(double pan, double tilt) override { b_.commandPanTilt(pan, tilt); }
    void stop() override {
      const PanTiltState s = b_.panTiltState();
      if (s.fault.empty()) b_.commandPanTilt(s.measured.x(), s.measured.y());
    }
    PanTiltState state() const override {
      b_.awaitFirstState(b_.pan_tilt_state_seen, b_.c.pan_tilt.state_timeout_s,
                         [this] { return b_.pan_tilt.stamp_s >= 0; });
      return b_.panTiltState();
    }

   private:
    Impl& b_;
  };
  Camera camera{*this};
  ArmDriver arm{*this};
  PanTiltDriver pan_tilt_driver{*this};

  bool owns_ros = false;  // this bridge called ros::init, so it calls ros::shutdown

  explicit Impl(const RosBridgeConfig& cfg) : c(cfg) {}

  void spin(double wait_s) { queue.callAvailable(ros::WallDuration(std::max(0.0, wait_s))); }

  // A driver's first state: its topics come over connections of their own, so at the
  // start one can arrive before another (joint states before the gripper pose: the
  // "no gripper pose" that failed cli.ros once). The first query waits for all of
  // them, up to the state timeout (robot clock, Deadline's wall backstop); a topic
  // still silent then is reported as before.
  template <class Ready>
  void awaitFirstState(bool& seen, double timeout_s, Ready ready) {
    if (seen) return;
    const Deadline d(timeout_s);
    while (!ready() && !d.passed() && ros::ok()) spin(0.01);
    seen = true;
  }
  bool arm_state_seen = false, pan_tilt_state_seen = false;

  // --- camera -------------------------------------------------------------
  void onColour(const sensor_msgs::ImageConstPtr& m) {
    colours.push_back(m);
    pair();
  }
  void onDepth(const sensor_msgs::ImageConstPtr& m) {
    depths.push_back(m);
    pair();
  }
  void onInfo(const sensor_msgs::CameraInfoConstPtr& m) {
    info = m;
    if (pending_cloud) takePendingCloud();
    pair();
  }
  // A cloud before any camera_info waits for one (its publisher may connect later than
  // the cloud's), up to the camera timeout; a topic with none at all gets intrinsics
  // fitted to its XYZ grid, as the bag reader does.
  void onCloud(const sensor_msgs::PointCloud2ConstPtr& m) {
    if (info || fitted) return cloudFrame(*m);
    if (!pending_cloud) pending_since_wall = wallNow();
    pending_cloud = m;  // the newest; the wait runs from the first
  }
  void takePendingCloud() {
    const sensor_msgs::PointCloud2ConstPtr p = std::move(pending_cloud);
    pending_cloud.reset();
    cloudFrame(*p);
  }
  void promotePendingCloud() {
    if (pending_cloud && wallNow() - pending_since_wall > c.camera.timeout_s) takePendingCloud();
  }
  void cloudFrame(const sensor_msgs::PointCloud2& m) {
    try {
      RgbdFrame f;
      const std::string what = "topic " + c.camera.cloud_topic + " at " + stampText(m.header.stamp.toSec());
      cv::Mat xyz;
      const bool fit = !info && !fitted;
      cloudToImages(m, what, f, fit ? &xyz : nullptr);
      if (fit) {
        const IntrinsicsEstimate e = estimateIntrinsics(xyz, what);
        fitted = e.intrinsics;
        std::fprintf(stderr,
                     "vsgrasp: no camera_info on %s within %.2f s of the first cloud: intrinsics fitted to the cloud's "
                     "XYZ grid (fx %.2f, fy %.2f, cx %.2f, cy %.2f px; rms %.3f px)\n",
                     c.camera.info_topic.c_str(), c.camera.timeout_s, e.intrinsics.fx, e.intrinsics.fy, e.intrinsics.cx,
                     e.intrinsics.cy, std::max(e.rms_u_px, e.rms_v_px));
      }
      f.intrinsics = info ? toIntrinsics(*info, "topic " + c.camera.info_topic) : *fitted;
      if (f.intrinsics.width == 0 && f.intrinsics.height == 0)  // some drivers leave the size out
        f.intrinsics.width = f.depth.cols, f.intrinsics.height = f.depth.rows;
      checkIntrinsicsSize(f.intrinsics, f.depth, what, "cloud", info ? c.camera.info_topic : "the first cloud");
      finishFrame(std::move(f), m.header.stamp.toSec(), m.header.frame_id);
    } catch (const Error& e) {
      camera_error = e.what();
    }
  }
  // The newest colour image with a depth image of the same stamp (drivers stamp a
  // registered pair alike); older unpaired images are dropped.
  void pair() {
    if (!info) return;
    while (colours.size() > 8) colours.pop_front();
    while (depths.size() > 8) depths.pop_front();
    for (auto c_it = colours.rbegin(); c_it != colours.rend(); ++c_it) {
      for (auto d_it = depths.begin(); d_it != depths.end(); ++d_it) {
        if ((*d_it)->header.stamp != (*c_it)->header.stamp) continue;
        const sensor_msgs::ImageConstPtr col = *c_it, dep = *d_it;
        colours.erase(colours.begin(), c_it.base());
        depths.erase(depths.begin(), std::next(d_it));
        try {
          const double t = col->header.stamp.toSec();
          RgbdFrame f;
          f.color = colourImage(*col, "topic " + c.camera.color_topic + " at " + stampText(t));
          f.depth = depthImage(*dep, "topic " + c.camera.depth_topic + " at " + stampText(t));
          f.intrinsics = toIntrinsics(*info, "topic " + c.camera.info_topic);
          finishFrame(std::move(f), t, col->header.frame_id);
        } catch (const Error& e) {
          camera_error = e.what();
        }
        return;
      }
    }
  }
  void finishFrame(RgbdFrame f, double stamp, const std::string& frame_id) {
    if (stamp <= grabbed_stamp) return;  // a frame already handled (resent, or a frozen driver): not a new one
    f.stamp_s = stamp;
    f.frame_id = frame_id.empty() ? c.camera_frame : frame_id;
    validateFrame(f, "camera " + camera.name());
    frame = std::move(f);
    last_frame_wall = wallNow();
    last_frame_stamp = stamp;
  }

  RgbdFrame grab() {
    const bool first = grabbed_stamp < -1e299;
    // Before the first frame a wall-clock wait: a simulated robot's clock has not started.
    const double timeout = first ? c.camera.first_frame_timeout_s : c.camera.timeout_s;
    const double t0 = wallNow();
    const Deadline deadline(timeout);
    while (!frame) {
      if (!camera_error.empty()) {
        const std::string e = camera_error;
        camera_error.clear();
        throw Error(e);
      }
      if (!ros::ok()) throw Error("ROS is shutting down");
      promotePendingCloud();
      if (frame) break;
      if (first ? wallNow() - t0 > timeout : deadline.passed())
        throw Error("no frame for " + std::to_string(timeout) + " s on " +
                    (c.camera.input == "cloud"
                         ? c.camera.cloud_topic
                         : c.camera.color_topic + " + " + c.camera.depth_topic + " + " + c.camera.info_topic));
      spin(0.002);
    }
    RgbdFrame f = std::move(*frame);
    frame.reset();
    grabbed_stamp = f.stamp_s;
    if (c.camera_only) {
      grab_wall = wallNow();
      return f;  // pose unknown
    }
    // The other inputs of this step at the frame's exposure: wait (bounded) for states stamped at or after it.
    const Deadline sync(c.state_sync_s);
    auto fresh = [&] {
      return arm_joints.stamp_s >= f.stamp_s && pan_tilt.stamp_s >= f.stamp_s &&
             (!arm_pose || arm_pose->first >= f.stamp_s) && (status_stamp < 0 || status_stamp >= f.stamp_s) &&
             (!referee.received || referee.stamp_s >= f.stamp_s);
    };
    while (c.state_sync_s > 0 && !fresh() && !sync.passed()) spin(0.001);
    // The camera's pose at the frame's stamp.
    const ros::Time at(f.stamp_s);
    std::string tf_error;
    if (!tf->canTransform(c.base_frame, f.frame_id, at, ros::Duration(0), &tf_error)) {
      const Deadline tf_wait(c.camera.tf_timeout_s);
      while (!tf->canTransform(c.base_frame, f.frame_id, at, ros::Duration(0), &tf_error) && !tf_wait.passed())
        spin(0.001);
    }
    try {
      const geometry_msgs::TransformStamped T = tf->lookupTransform(c.base_frame, f.frame_id, at);
      Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
      P.translation() =
          Eigen::Vector3d(T.transform.translation.x, T.transform.translation.y, T.transform.translation.z);
      P.linear() = Eigen::Quaterniond(T.transform.rotation.w, T.transform.rotation.x, T.transform.rotation.y,
                                      T.transform.rotation.z)
                       .normalized()
                       .toRotationMatrix();
      f.T_base_camera = P;
      f.pose_known = true;
      grab_wall = wallNow();
    } catch (const std::exception& e) {
      throw Error("no transform " + c.base_frame + " -> " + f.frame_id + " at the frame's stamp " +
                  stampText(f.stamp_s) + " (tf: " + e.what() + ")");
    }
    return f;
  }

  // --- arm ------------------------------------------------------------------
  static void readJoints(const sensor_msgs::JointState& m, const std::vector<std::string>& names, StampedJoints& out,
                         const std::string& topic) {
    StampedJoints j;
    j.stamp_s = m.header.stamp.toSec();
    j.wall_s = robotNow();
    for (const std::string& n : names) {
      std::size_t i = 0;
      while (i < m.name.size() && m.name[i] != n) ++i;
      if (i == m.name.size() || i >= m.position.size()) return;  // a message of other joints on the same topic
      j.q.push_back(m.position[i]);
      j.v.push_back(i < m.velocity.size() ? m.velocity[i] : 0.0);
    }
    (void)topic;
    out = std::move(j);
  }
  void onArmJoints(const sensor_msgs::JointStateConstPtr& m) {
    readJoints(*m, c.arm.joint_names, arm_joints, c.arm.joint_states_topic);
  }
  void onArmPose(const geometry_msgs::PoseStampedConstPtr& m) {
    try {
      arm_pose = std::make_pair(m->header.stamp.toSec(), toIsometry(m->pose));
    } catch (const Error&) {
    }
  }
  void onStatus(const actionlib_msgs::GoalStatusArrayConstPtr& m) {
    status_stamp = m->header.stamp.toSec();
    arm_active = false;
    for (const actionlib_msgs::GoalStatus& s : m->status_list)
      arm_active = arm_active || s.status == actionlib_msgs::GoalStatus::ACTIVE ||
                   s.status == actionlib_msgs::GoalStatus::PENDING;
  }
  void onAck(const std_msgs::StringConstPtr& m) { acks.push_back(m->data); }

  void commandPose(const Eigen::Isometry3d& T) {
    geometry_msgs::PoseStamped m;
    m.header.frame_id = c.base_frame;
    m.header.stamp = ros::Time(std::max(0.0, last_frame_stamp));
    m.pose = toPose(T);
    acks.clear();
    pose_cmd.publish(m);
    ++commands;
    if (!c.arm.ack_topic.empty()) {
      const Deadline ack_wait(c.arm.ack_timeout_s);
      while (acks.empty()) {
        if (ack_wait.passed())
          throw Error("no answer on " + c.arm.ack_topic + " within " + std::to_string(c.arm.ack_timeout_s) +
                      " s to the pose command on " + c.arm.pose_command_topic);
        spin(0.001);
      }
      const std::string a = acks.front();
      acks.pop_front();
      if (a.rfind("out_of_reach", 0) == 0) throw OutOfReach(a);
      if (a != "ok") throw Error("pose command refused: " + a);
    }
    commanded_pose = T;
  }

  ArmState armState() const {
    ArmState s;
    if (arm_joints.stamp_s < 0) {
      s.fault = "no joint state on " + c.arm.joint_states_topic;
      return s;
    }
    if (robotNow() - arm_joints.wall_s > c.arm.state_timeout_s) {
      s.fault =
          "no joint state on " + c.arm.joint_states_topic + " for " + std::to_string(c.arm.state_timeout_s) + " s";
      return s;
    }
    if (!arm_pose) {
      s.fault = "no gripper pose on " + c.arm.pose_topic;
      return s;
    }
    s.stamp_s = arm_joints.stamp_s;
    s.measured = arm_joints.q;
    s.commanded = arm_joints.q;  // the joint goals are the arm controller's own
    s.commanded_pose = commanded_pose;
    s.estimated_pose = arm_pose->second;
    s.gripper_width_m = commanded_opening;
    s.moving = arm_active;
    return s;
  }

  // --- pan-tilt --------------------------------------------------------------
  void onPanTilt(const sensor_msgs::JointStateConstPtr& m) {
    readJoints(*m, {c.pan_tilt.pan_joint, c.pan_tilt.tilt_joint}, pan_tilt, c.pan_tilt.joint_states_topic);
  }
  void commandPanTilt(double pan, double tilt) {
    const Eigen::Vector2d q = Eigen::Vector2d(pan, tilt).cwiseMax(c.pan_tilt.min_rad).cwiseMin(c.pan_tilt.max_rad);
    std_msgs::Float64 m;
    m.data = q.x();
    pan_cmd.publish(m);
    m.data = q.y();
    tilt_cmd.publish(m);
    commands += 2;
    pt_commanded = q;
    pt_commanded_set = true;
  }
  PanTiltState panTiltState() const {
    PanTiltState s;
    if (pan_tilt.stamp_s < 0) {
      s.fault = "no joint state of " + c.pan_tilt.pan_joint + " and " + c.pan_tilt.tilt_joint + " on " +
                c.pan_tilt.joint_states_topic;
      return s;
    }
    if (robotNow() - pan_tilt.wall_s > c.pan_tilt.state_timeout_s) {
      s.fault = "no joint state on " + c.pan_tilt.joint_states_topic + " for " +
                std::to_string(c.pan_tilt.state_timeout_s) + " s";
      return s;
    }
    s.stamp_s = pan_tilt.stamp_s;
    s.measured = Eigen::Vector2d(pan_tilt.q[0], pan_tilt.q[1]);
    s.commanded = pt_commanded_set ? pt_commanded : s.measured;
    return s;
  }

  // --- referee -------------------------------------------------------------
  void onReferee(const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const diagnostic_msgs::DiagnosticStatus& st : m->status) {
      if (st.name != "grasp_referee") continue;
      RosRefereeState r;
      r.received = true;
      r.stamp_s = m->header.stamp.toSec();
      for (const diagnostic_msgs::KeyValue& kv : st.values) {
        if (kv.key == "touched_before_closing") r.touched_before_closing = kv.value == "true";
        if (kv.key == "knocked_over") r.knocked_over = kv.value == "true";
        if (kv.key == "held_by_both_fingers") r.held_by_both_fingers = kv.value == "true";
        if (kv.key == "object_rise_m") r.object_rise_m = std::atof(kv.value.c_str());
      }
      referee = r;
    }
  }
};

RosBridge::RosBridge(const RosBridgeConfig& c, double master_timeout_s) : impl_(std::make_unique<Impl>(c)) {
  impl_->owns_ros = startRosNode(c.node_name, master_timeout_s);
  Impl& b = *impl_;
  b.nh = std::make_unique<ros::NodeHandle>();
  b.nh->setCallbackQueue(&b.queue);
  b.tf = std::make_unique<tf2_ros::Buffer>(ros::Duration(30));
  // The listener spins its own thread and queue: tf is thread-safe, the rest is not touched by it.
  if (!c.camera_only) b.tf_listener = std::make_unique<tf2_ros::TransformListener>(*b.tf);
  ros::NodeHandle& nh = *b.nh;
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  if (c.camera.input == "cloud") {
    b.subs.push_back(nh.subscribe(c.camera.cloud_topic, 2, &Impl::onCloud, &b, hints));
  } else {
    b.subs.push_back(nh.subscribe(c.camera.color_topic, 4, &Impl::onColour, &b, hints));
    b.subs.push_back(nh.subscribe(c.camera.depth_topic, 4, &Impl::onDepth, &b, hints));
  }
  b.subs.push_back(nh.subscribe(c.camera.info_topic, 2, &Impl::onInfo, &b, hints));
  if (c.camera_only) return;
  b.subs.push_back(nh.subscribe(c.arm.joint_states_topic, 10, &Impl::onArmJoints, &b, hints));
  b.subs.push_back(nh.subscribe(c.arm.pose_topic, 10, &Impl::onArmPose, &b, hints));
  b.subs.push_back(nh.subscribe(c.arm.status_topic, 10, &Impl::onStatus, &b, hints));
  if (!c.arm.ack_topic.empty()) b.subs.push_back(nh.subscribe(c.arm.ack_topic, 10, &Impl::onAck, &b, hints));
  b.subs.push_back(nh.subscribe(c.pan_tilt.joint_states_topic, 10, &Impl::onPanTilt, &b, hints));
  b.subs.push_back(nh.subscribe(c.referee_topic, 10, &Impl::onReferee, &b, hints));
  b.pose_cmd = nh.advertise<geometry_msgs::PoseStamped>(c.arm.pose_command_topic, 10);
  b.gripper_cmd = nh.advertise<std_msgs::Float64>(c.arm.gripper_command_topic, 10);
  b.stop_cmd = nh.advertise<std_msgs::Empty>(c.arm.stop_topic, 10);
  b.pan_cmd = nh.advertise<std_msgs::Float64>(c.pan_tilt.pan_command_topic, 10);
  b.tilt_cmd = nh.advertise<std_msgs::Float64>(c.pan_tilt.tilt_command_topic, 10);
  b.markers = nh.advertise<visualization_msgs::MarkerArray>(c.markers_topic, 10);
  b.state = nh.advertise<diagnostic_msgs::DiagnosticArray>(c.state_topic, 10);
  b.outcome = nh.advertise<std_msgs::String>(c.outcome_topic, 1, true);
}

RosBridge::~RosBridge() {
  if (!impl_) return;
  const bool owns_ros = impl_->owns_ros;
  impl_->subs.clear();
  impl_->tf_listener.reset();
  impl_->nh.reset();
  impl_.reset();
  // The node ends with the bridge: roscpp's threads stop and its connections close.
  if (owns_ros) ros::shutdown();
}

RgbdCamera& RosBridge::camera() { return impl_->camera; }
Arm& RosBridge::arm() { return impl_->arm; }
PanTilt& RosBridge::panTilt() { return impl_->pan_tilt_driver; }
RosRefereeState RosBridge::referee() const { return impl_->referee; }
long RosBridge::commandsPublished() const { return impl_->commands; }
double RosBridge::lastFrameWall_s() const { return impl_->last_frame_wall; }
double RosBridge::lastFrameStamp_s() const { return impl_->last_frame_stamp; }
double RosBridge::lastGrabWall_s() const { return impl_->grab_wall; }
double RosBridge::rosNow_s() const { return ros::Time::now().toSec(); }
void RosBridge::spinFor(double seconds) {
  const double t0 = wallNow();
  do impl_->spin(std::min(0.01, std::max(0.0, seconds - (wallNow() - t0))));
  while (wallNow() - t0 < seconds);
}

void RosBridge::publishState(const RosTaskState& s) {
  diagnostic_msgs::DiagnosticArray a;
  a.header.stamp = ros::Time(std::max(0.0, s.stamp_s));
  a.header.frame_id = impl_->c.base_frame;
  diagnostic_msgs::DiagnosticStatus st;
  st.name = "vsgrasp task";
  st.hardware_id = impl_->c.node_name;
  st.level = s.outcome == "error" ? diagnostic_msgs::DiagnosticStatus::ERROR : diagnostic_msgs::DiagnosticStatus::OK;
  st.message = s.outcome.empty() ? s.phase : s.outcome;
  auto kv = [&](const std::string& k, const std::string& v) {
    diagnostic_msgs::KeyValue x;
    x.key = k, x.value = v;
    st.values.push_back(x);
  };
  kv("phase", s.phase);
  kv("outcome", s.outcome);
  kv("commands", std::to_string(s.commands));
  char ms[32];
  std::snprintf(ms, sizeof ms, "%.3f", s.step_ms);
  kv("step_ms", ms);
  if (!s.message.empty()) kv("message", s.message);
  a.status.push_back(st);
  impl_->state.publish(a);
}

void RosBridge::publishOutcome(const std::string& outcome) {
  std_msgs::String m;
  m.data = outcome;
  impl_->outcome.publish(m);
}

void RosBridge::publishMarkers(const std::vector<RosMarker>& markers) {
  visualization_msgs::MarkerArray a;
  const ros::Time now(std::max(0.0, impl_->last_frame_stamp));
  for (const RosMarker& r : markers) {
    visualization_msgs::Marker m;
    m.header.frame_id = impl_->c.base_frame;
    m.header.stamp = now;
    m.ns = r.ns;
    m.id = r.id;
    m.action = r.remove ? visualization_msgs::Marker::DELETE : visualization_msgs::Marker::ADD;
    switch (r.shape) {
      case RosMarker::Shape::Cube:
        m.type = visualization_msgs::Marker::CUBE;
        break;
      case RosMarker::Shape::Sphere:
        m.type = visualization_msgs::Marker::SPHERE;
        break;
      case RosMarker::Shape::Cylinder:
        m.type = visualization_msgs::Marker::CYLINDER;
        break;
      case RosMarker::Shape::Arrow:
        m.type = visualization_msgs::Marker::ARROW;
        break;
    }
    m.pose = toPose(r.pose);
    m.lifetime = ros::Duration(r.lifetime_s);
    m.scale.x = r.scale.x(), m.scale.y = r.scale.y(), m.scale.z = r.scale.z();
    m.color.r = r.rgba[0], m.color.g = r.rgba[1], m.color.b = r.rgba[2], m.color.a = r.rgba[3];
    a.markers.push_back(m);
  }
  impl_->markers.publish(a);
}

void RosBridge::publishImage(const std::string& name, const cv::Mat& img, double stamp_s) {
  if (img.empty() || (img.type() != CV_8UC3 && img.type() != CV_8UC1)) return;
  auto it = impl_->images.find(name);
  if (it == impl_->images.end())
    it = impl_->images
             .emplace(name, impl_->nh->advertise<sensor_msgs::Image>(impl_->c.debug_image_prefix + name, 1, true))
             .first;
  sensor_msgs::Image m;
  m.header.stamp = ros::Time(std::max(0.0, stamp_s));
  m.header.frame_id = impl_->c.camera_frame;
  m.height = std::uint32_t(img.rows), m.width = std::uint32_t(img.cols);
  m.encoding = img.type() == CV_8UC3 ? "bgr8" : "mono8";
  m.step = std::uint32_t(img.cols * img.elemSize());
  m.data.resize(std::size_t(m.step) * m.height);
  for (int v = 0; v < img.rows; ++v) std::memcpy(m.data.data() + std::size_t(v) * m.step, img.ptr(v), m.step);
  it->second.publish(m);
}

// ---------------------------------------------------------------------------

namespace {

class RosTopicFrameSource : public FrameSource {
 public:
  RosTopicFrameSource(const std::string& path, const FrameSourceOptions&) : spec_(path.substr(4)) {
    RosBridgeConfig c;
    c.camera_only = true;
    c.node_name = "vsgrasp_frames";
    std::vector<std::string> t;
    std::string cur;
    for (char ch : spec_ + ",") {
      if (ch == ',') {
        if (!cur.empty()) t.push_back(cur);
        cur.clear();
      } else {
        cur += ch;
      }
    }
    const auto sibling = cameraInfoTopicBeside;
    if (t.size() == 1) {
      c.camera.input = "cloud";
      c.camera.cloud_topic = t[0];
      c.camera.info_topic = sibling(t[0]);
    } else if (t.size() == 2 || t.size() == 3) {
      c.camera.input = "images";
      c.camera.color_topic = t[0];
      c.camera.depth_topic = t[1];
      c.camera.info_topic = t.size() == 3 ? t[2] : sibling(t[0]);
    } else {
      throw Error(path + ": expected ros:CLOUD_TOPIC or ros:COLOR_TOPIC,DEPTH_TOPIC[,CAMERA_INFO_TOPIC]");
    }
    c.camera.timeout_s = 2.0;
    c.camera.first_frame_timeout_s = 10.0;
    describe_ = "ROS topic" + std::string(t.size() == 1 ? " " + t[0] : "s " + spec_) + ", intrinsics from " +
                c.camera.info_topic + (t.size() == 1 ? " (fitted to the cloud when none comes)" : "");
    bridge_ = std::make_unique<RosBridge>(c);
  }
  std::optional<RgbdFrame> next() override {
    try {
      RgbdFrame f = bridge_->camera().grab();
      ++frames_;
      return f;
    } catch (const Error& e) {
      if (frames_ > 0 && std::string(e.what()).rfind("no frame for", 0) == 0) return std::nullopt;  // the stream ended
      throw Error("ros:" + spec_ + ": " + e.what());
    }
  }
  std::string describe() const override { return describe_; }

 private:
  std::string spec_, describe_;
  std::unique_ptr<RosBridge> bridge_;
  long frames_ = 0;
};

}  // namespace

void registerRosFrameSource() {
  registerFrameSourceFactory("ros:", [](const std::string& path, const FrameSourceOptions& o) {
    return std::make_unique<RosTopicFrameSource>(path, o);
  });
}

}  // namespace vsgrasp
