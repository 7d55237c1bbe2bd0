#pragma once
// The process's ROS node, shared by the bridge and the robot side: the first of them
// starts roscpp, and whichever started it shuts it down when its node ends.
#include <ros/ros.h>

#include <cstdlib>
#include <string>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/ros/ros_robot_side.h"  // steadyNow_s

namespace vsgrasp {

// Starts roscpp as `node_name` unless it runs already, then waits up to
// `master_timeout_s` for the master (throws naming ROS_MASTER_URI). True when this
// call started roscpp: the caller then calls ros::shutdown() when its node ends.
inline bool startRosNode(const std::string& node_name, double master_timeout_s) {
  bool started = false;
  if (!ros::isInitialized()) {
    ros::M_string remappings;
    ros::init(remappings, node_name, ros::init_options::NoSigintHandler | ros::init_options::NoRosout);
    started = true;
  }
  const char* uri = std::getenv("ROS_MASTER_URI");
  const double t0 = steadyNow_s();
  while (!ros::master::check()) {
    if (steadyNow_s() - t0 > master_timeout_s)
      throw Error(std::string("no ROS master answers at ROS_MASTER_URI=") +
                  (uri ? uri : "(unset: http://localhost:11311)") + " (start roscore, or set ROS_MASTER_URI)");
    ros::WallDuration(0.1).sleep();
  }
  return started;
}

}  // namespace vsgrasp
