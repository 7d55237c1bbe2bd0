# The ROS 1 bridge (`vsgrasp ros`, drivers/ros): topics, frames and timeouts of a
# robot that speaks ROS. `vsgrasp ros-sim` (the simulated robot as a ROS node) reads
# the same file, so both sides agree. All fields required; the values written here
# are the defaults. Stamps: every message's header stamp, on the camera's clock.
node_name: vsgrasp                  # text, the ROS node's name (no '/')
base_frame: base                    # tf frame of the arm's base (robot.yaml's base frame)
camera_frame: camera_color_optical_frame  # tf frame of the camera's optical frame (used when
                                    #   a frame's header has no frame_id)
camera:
  input: images                     # images | cloud: colour + depth sensor_msgs/Image + CameraInfo, or one
                                    #   organised sensor_msgs/PointCloud2 (x, y, z, rgb float32) + CameraInfo
  color_topic: /camera/color/image_raw                   # sensor_msgs/Image rgb8 or bgr8
  depth_topic: /camera/aligned_depth_to_color/image_raw  # sensor_msgs/Image 16UC1 (mm) or 32FC1 (m), registered
                                    #   to colour and stamped alike (pairs are matched by exact stamp)
  info_topic: /camera/color/camera_info                  # sensor_msgs/CameraInfo of the registered frames
  cloud_topic: /camera/depth_registered/points           # sensor_msgs/PointCloud2, input: cloud only
  timeout_s: 0.3                    # s, range [0.01, 10]: no complete frame for this long -> the task stops the arm
                                    #   and the pan-tilt and ends as an error naming the topics (watchdog)
  first_frame_timeout_s: 10        # s, range [0.01, 600]: the same before the first frame (drivers starting up)
  tf_timeout_s: 0.05                # s, range [0, 1]: wait for base_frame -> the frame's frame_id at its stamp
arm:
  name: ros arm                     # text, names the arm in errors
  pose_command_topic: /arm/command_pose   # geometry_msgs/PoseStamped out: gripper basis G (robot.yaml) in
                                    #   base_frame, for the arm's Cartesian controller (a straight line there)
  joint_states_topic: /arm/joint_states   # sensor_msgs/JointState in: the arm's joints
  joint_names: j1, j2, j3, j4, j5, j6, j7 # names, comma separated: the arm's joints in the message
  pose_topic: /arm/gripper_pose     # geometry_msgs/PoseStamped in: the controller's own estimate of G in
                                    #   base_frame (its kinematics of its encoders, errors and all)
  status_topic: /arm/status         # actionlib_msgs/GoalStatusArray in: the arm is moving while a goal is
                                    #   PENDING or ACTIVE (a trajectory action server's status topic)
  ack_topic: /arm/command_result    # std_msgs/String in: "ok" or "out_of_reach: WHY" per pose command, from a
                                    #   controller that reports refusals; "" = none (every command taken)
  ack_timeout_s: 1.0                # s, range [0.01, 10]: wait for that answer
  gripper_command_topic: /gripper/command  # std_msgs/Float64 out: the gripper's inner opening (m)
  stop_topic: /arm/stop             # std_msgs/Empty out: stop where you are (the task's faults and watchdog)
  state_timeout_s: 0.5              # s, range [0.01, 10]: no joint state (wall clock) for this long is a fault
pan_tilt:
  driver: topics                    # topics | dynamixel: the mount's position controllers on the topics below, or
                                    #   the Dynamixel X-series mount driven directly by vsgrasp (DynamixelPanTilt;
                                    #   its states re-stamped onto the frames' clock, ROS time)
  dynamixel_config: pan_tilt_dynamixel.yaml  # file, driver: dynamixel only; relative to this file's folder
  name: ros pan-tilt                # text, names the mount in errors (driver: topics)
  pan_command_topic: /pan_tilt/pan_position_controller/command    # std_msgs/Float64 out, rad
  tilt_command_topic: /pan_tilt/tilt_position_controller/command  # std_msgs/Float64 out, rad (positive looks down)
  joint_states_topic: /pan_tilt/joint_states  # sensor_msgs/JointState in
  pan_joint: pan                    # text, the pan joint's name in that message
  tilt_joint: tilt                  # text, the tilt joint's name, not pan_joint
  pan_min_rad: -1.57                # rad, range [-3.14159, 3.14159] (pi): commands are clipped to [min, max]
  pan_max_rad: 1.57                 # rad, range [-3.14159, 3.14159] (pi), > pan_min_rad
  tilt_min_rad: -0.5                # rad, range [-3.14159, 3.14159] (pi)
  tilt_max_rad: 1.3                 # rad, range [-3.14159, 3.14159] (pi), > tilt_min_rad
  state_timeout_s: 0.5              # s, range [0.01, 10]: no joint state (wall clock) for this long is a fault
referee_topic: /vsgrasp/referee     # diagnostic_msgs/DiagnosticArray in, status "grasp_referee" with values
                                    #   touched_before_closing, knocked_over, held_by_both_fingers (true/false)
                                    #   and object_rise_m (m): the simulation's judge, or an operator's tool
state_sync_s: 0.05                  # s, range [0, 1]: after a frame, wait at most this long for the arm, pan-tilt
                                    #   and referee messages stamped at or after it (0 = take what arrived)
markers_topic: /vsgrasp/markers     # visualization_msgs/MarkerArray out: object, target, gripper estimate, E1/E2
state_topic: /vsgrasp/state         # diagnostic_msgs/DiagnosticArray out, once per control step (after its
                                    #   commands): phase, outcome, commands published so far
outcome_topic: /vsgrasp/outcome     # std_msgs/String out, latched: the paper's outcome, or "error: ..."
debug_image_prefix: /vsgrasp/debug/ # sensor_msgs/Image out, latched, one topic per debug image name
