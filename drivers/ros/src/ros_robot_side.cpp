#include "vsgrasp/ros/ros_robot_side.h"

#include <actionlib_msgs/GoalStatusArray.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Empty.h>
#include <std_msgs/Float64.h>
#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>

#include <chrono>
#include <cstdlib>

#include "pose_messages.h"
#include "ros_node.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag/frame_messages.h"

namespace vsgrasp {

double steadyNow_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct RosRobotSide::Impl {
  RosBridgeConfig c;
  ros::CallbackQueue queue;
  std::unique_ptr<ros::NodeHandle> nh;
  ros::Publisher clock, colour, depth, info, cloud, tf, arm_joints, arm_pose, arm_status, pan_tilt, referee, ack;
  std::vector<ros::Subscriber> subs;
  long commands = 0;
  std::optional<RosTaskState> state;
  std::optional<std::string> outcome;
  std::optional<double> pan, tilt;
  double last_stop = -1;
  bool camera_alive = true;
  bool owns_ros = false;  // this node called ros::init, so it calls ros::shutdown
  double info_delay_s = 0, first_frame_stamp = -1;
  sensor_msgs::Image colour_msg, depth_msg;
  sensor_msgs::PointCloud2 cloud_msg;
  RosRobotSide* self = nullptr;

  void onPose(const geometry_msgs::PoseStampedConstPtr& m) {
    ++commands;
    std_msgs::String a;
    try {
      const Eigen::Isometry3d T = toIsometry(m->pose);
      a.data = self->on_pose ? self->on_pose(T) : "ok";
    } catch (const Error& e) {
      a.data = std::string("error: ") + e.what();
    }
    if (!c.arm.ack_topic.empty()) ack.publish(a);
  }
  void onGripper(const std_msgs::Float64ConstPtr& m) {
    ++commands;
    if (self->on_gripper) self->on_gripper(m->data);
  }
  void onStop(const std_msgs::EmptyConstPtr&) {
    ++commands;
    last_stop = steadyNow_s();
    if (self->on_stop) self->on_stop();
  }
  void onPan(const std_msgs::Float64ConstPtr& m) {
    ++commands;
    pan = m->data;
    axes();
  }
  void onTilt(const std_msgs::Float64ConstPtr& m) {
    ++commands;
    tilt = m->data;
    axes();
  }
  void axes() {
    if (!pan || !tilt) return;
    if (self->on_pan_tilt) self->on_pan_tilt(*pan, *tilt);
    pan.reset(), tilt.reset();
  }
  void onState(const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& st : m->status) {
      RosTaskState s;
      s.stamp_s = m->header.stamp.toSec();
      for (const auto& kv : st.values) {
        if (kv.key == "phase") s.phase = kv.value;
        if (kv.key == "outcome") s.outcome = kv.value;
        if (kv.key == "commands") s.commands = std::atol(kv.value.c_str());
        if (kv.key == "message") s.message = kv.value;
        if (kv.key == "step_ms") s.step_ms = std::atof(kv.value.c_str());
      }
      state = s;
    }
  }
  void onOutcome(const std_msgs::StringConstPtr& m) { outcome = m->data; }
};

RosRobotSide::RosRobotSide(const RosBridgeConfig& c, const std::string& node_name, double master_timeout_s)
    : impl_(std::make_unique<Impl>()) {
  Impl& b = *impl_;
  b.c = c;
  b.self = this;
  b.owns_ros = startRosNode(node_name, master_timeout_s);
  b.nh = std::make_unique<ros::NodeHandle>();
  b.nh->setCallbackQueue(&b.queue);
  ros::NodeHandle& nh = *b.nh;
  b.clock = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
  if (c.camera.input == "cloud") {
    b.cloud = nh.advertise<sensor_msgs::PointCloud2>(c.camera.cloud_topic, 2);
  } else {
    b.colour = nh.advertise<sensor_msgs::Image>(c.camera.color_topic, 2);
    b.depth = nh.advertise<sensor_msgs::Image>(c.camera.depth_topic, 2);
  }
  b.info = nh.advertise<sensor_msgs::CameraInfo>(c.camera.info_topic, 2);
  b.tf = nh.advertise<tf2_msgs::TFMessage>("/tf", 50);
  b.arm_joints = nh.advertise<sensor_msgs::JointState>(c.arm.joint_states_topic, 10);
  b.arm_pose = nh.advertise<geometry_msgs::PoseStamped>(c.arm.pose_topic, 10);
  b.arm_status = nh.advertise<actionlib_msgs::GoalStatusArray>(c.arm.status_topic, 10);
  b.pan_tilt = nh.advertise<sensor_msgs::JointState>(c.pan_tilt.joint_states_topic, 10);
  b.referee = nh.advertise<diagnostic_msgs::DiagnosticArray>(c.referee_topic, 10);
  if (!c.arm.ack_topic.empty()) b.ack = nh.advertise<std_msgs::String>(c.arm.ack_topic, 10);
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  b.subs.push_back(nh.subscribe(c.arm.pose_command_topic, 50, &Impl::onPose, &b, hints));
  b.subs.push_back(nh.subscribe(c.arm.gripper_command_topic, 50, &Impl::onGripper, &b, hints));
  b.subs.push_back(nh.subscribe(c.arm.stop_topic, 50, &Impl::onStop, &b, hints));
  b.subs.push_back(nh.subscribe(c.pan_tilt.pan_command_topic, 50, &Impl::onPan, &b, hints));
  b.subs.push_back(nh.subscribe(c.pan_tilt.tilt_command_topic, 50, &Impl::onTilt, &b, hints));
  b.subs.push_back(nh.subscribe(c.state_topic, 50, &Impl::onState, &b, hints));
  b.subs.push_back(nh.subscribe(c.outcome_topic, 2, &Impl::onOutcome, &b, hints));
}

RosRobotSide::~RosRobotSide() {
  const bool owns_ros = impl_->owns_ros;
  impl_.reset();  // publishers and subscribers first, while roscpp still runs
  // The node ends with this object: roscpp's threads stop and its connections close.
  if (owns_ros) ros::shutdown();
}

void RosRobotSide::publishClock(double t_s) {
  rosgraph_msgs::Clock m;
  m.clock = ros::Time(t_s);
  impl_->clock.publish(m);
}

void RosRobotSide::publishFrame(const RgbdFrame& f, const Eigen::Isometry3d& T_base_camera) {
  Impl& b = *impl_;
  if (!b.camera_alive) return;
  const ros::Time t(f.stamp_s);
  tf2_msgs::TFMessage tfm;
  geometry_msgs::TransformStamped T;
  T.header.stamp = t;
  T.header.frame_id = b.c.base_frame;
  T.child_frame_id = b.c.camera_frame;
  const Eigen::Quaterniond q(T_base_camera.rotation());
  T.transform.translation.x = T_base_camera.translation().x();
  T.transform.translation.y = T_base_camera.translation().y();
  T.transform.translation.z = T_base_camera.translation().z();
  T.transform.rotation.w = q.w(), T.transform.rotation.x = q.x(), T.transform.rotation.y = q.y(),
  T.transform.rotation.z = q.z();
  tfm.transforms.push_back(T);
  b.tf.publish(tfm);
  std_msgs::Header h;
  h.stamp = t;
  h.frame_id = b.c.camera_frame;
  if (b.first_frame_stamp < 0) b.first_frame_stamp = f.stamp_s;
  if (f.stamp_s - b.first_frame_stamp >= b.info_delay_s) b.info.publish(cameraInfoOf(f.intrinsics, h));
  if (b.c.camera.input == "cloud") {
    frameToCloud(f, b.c.camera_frame, b.cloud_msg);
    b.cloud.publish(b.cloud_msg);
  } else {
    frameToImages(f, b.c.camera_frame, b.colour_msg, b.depth_msg);
    b.depth.publish(b.depth_msg);
    b.colour.publish(b.colour_msg);
  }
}

void RosRobotSide::publishArm(const RosArmReport& a) {
  Impl& b = *impl_;
  const ros::Time t(a.stamp_s);
  sensor_msgs::JointState js;
  js.header.stamp = t;
  js.name = b.c.arm.joint_names;
  js.position = a.joints;
  js.velocity = a.joint_velocities;
  b.arm_joints.publish(js);
  geometry_msgs::PoseStamped p;
  p.header.stamp = t;
  p.header.frame_id = b.c.base_frame;
  p.pose = toPose(a.estimated_pose);
  b.arm_pose.publish(p);
  actionlib_msgs::GoalStatusArray st;
  st.header.stamp = t;
  if (a.moving) {
    actionlib_msgs::GoalStatus g;
    g.status = actionlib_msgs::GoalStatus::ACTIVE;
    g.goal_id.id = "motion";
    st.status_list.push_back(g);
  }
  b.arm_status.publish(st);
}

void RosRobotSide::publishPanTilt(double stamp_s, double pan_rad, double tilt_rad) {
  sensor_msgs::JointState js;
  js.header.stamp = ros::Time(stamp_s);
  js.name = {impl_->c.pan_tilt.pan_joint, impl_->c.pan_tilt.tilt_joint};
  js.position = {pan_rad, tilt_rad};
  impl_->pan_tilt.publish(js);
}

void RosRobotSide::publishReferee(const RosRefereeState& r) {
  diagnostic_msgs::DiagnosticArray a;
  a.header.stamp = ros::Time(r.stamp_s);
  diagnostic_msgs::DiagnosticStatus st;
  st.name = "grasp_referee";
  auto kv = [&](const std::string& k, const std::string& v) {
    diagnostic_msgs::KeyValue x;
    x.key = k, x.value = v;
    st.values.push_back(x);
  };
  kv("touched_before_closing", r.touched_before_closing ? "true" : "false");
  kv("knocked_over", r.knocked_over ? "true" : "false");
  kv("held_by_both_fingers", r.held_by_both_fingers ? "true" : "false");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", r.object_rise_m);
  kv("object_rise_m", buf);
  a.status.push_back(st);
  impl_->referee.publish(a);
}

void RosRobotSide::setCameraInfoDelay(double delay_s) { impl_->info_delay_s = delay_s; }

void RosRobotSide::stopCamera() {
  Impl& b = *impl_;
  b.camera_alive = false;
  b.colour.shutdown(), b.depth.shutdown(), b.cloud.shutdown(), b.info.shutdown();
}

long RosRobotSide::commandsReceived() const { return impl_->commands; }
std::optional<RosTaskState> RosRobotSide::lastState() const { return impl_->state; }
std::optional<std::string> RosRobotSide::outcome() const { return impl_->outcome; }
double RosRobotSide::lastStopWall_s() const { return impl_->last_stop; }

void RosRobotSide::spin(double seconds) {
  const double t0 = steadyNow_s();
  do impl_->queue.callAvailable(ros::WallDuration(std::min(0.002, std::max(0.0, seconds - (steadyNow_s() - t0)))));
  while (steadyNow_s() - t0 < seconds);
}

bool RosRobotSide::bridgeConnected() const {
  const Impl& b = *impl_;
  const bool cloud = b.c.camera.input == "cloud";
  const ros::Publisher& cam = cloud ? b.cloud : b.colour;
  // Every topic the bridge reads, its answers to commands included: a ROS 1 publisher drops
  // what it sends before a subscriber is connected (a lost first command_result: the bridge
  // gave up on the arm, a flake of cli.ros under load).
  return cam.getNumSubscribers() > 0 && (cloud || b.depth.getNumSubscribers() > 0) && b.info.getNumSubscribers() > 0 &&
         b.arm_joints.getNumSubscribers() > 0 && b.pan_tilt.getNumSubscribers() > 0 &&
         b.referee.getNumSubscribers() > 0 && (b.c.arm.ack_topic.empty() || b.ack.getNumSubscribers() > 0) &&
         b.subs[5].getNumPublishers() > 0 && b.subs[0].getNumPublishers() > 0;
}

}  // namespace vsgrasp
