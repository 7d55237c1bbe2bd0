# Nominal robot model (what the controller believes). Frames: `base` is the
# arm's base, x forward, y left, z up. All fields required; values are defaults.
name: iarm_on_platform              # text
arm:
  dof: 7                            # joints, range [6, 7], the arm's degrees of freedom
  reach_m: 0.90                     # m, range [0.1, 3], the arm's reach from its base
  position_error_m: 0.030           # m, range [0, 0.2], non-repeatable end-effector error
gripper:                            # paper Eq. (FingerPosWithMargin)
  width_m: 0.130                    # m, range [0.01, 0.5], g_w: distance between finger centres, fully open
  finger_width_m: 0.020             # m, range [0.002, 0.2], f_w
  finger_thickness_m: 0.015         # m, range [0.002, 0.2], f_t
  finger_length_m: 0.060            # m, range [0.005, 0.3], f_l
  max_opening_m: 0.110              # m, range [0.01, 0.5], inner opening fully open
  max_error_m: 0.040                # m, range [0, 0.3], epsilon: margin of the finger spaces E1/E2 where no method profile applies (vsgrasp view); grasp, trials and ros use the profile's track.epsilon_m
pan_tilt:
  pan_axis_in_base_m: [-0.10, 0.55, 0.65] # m, range [-5, 5], the pan joint on its (vertical) axis, 55 cm left of the arm
  tilt_height_m: 0.05               # m, range [0, 1], tilt axis above the pan joint
  camera_in_tilt_m: [0.03, 0.0, 0.04]     # m, range [-1, 1], optical centre in the tilt frame
  pan_min_rad: -1.57                # rad, range [-3.14159, 3.14159], pan commands below are clipped
  pan_max_rad: 1.57                 # rad, range [-3.14159, 3.14159], > pan_min_rad; pan commands above are clipped
  tilt_min_rad: -0.50               # rad, range [-1.5708, 1.5708], tilt commands below are clipped (positive tilt looks down)
  tilt_max_rad: 1.30                # rad, range [-1.5708, 1.5708], > tilt_min_rad; tilt commands above are clipped
  max_speed_rad_s: 2.0              # rad/s, range [0.01, 20], pan and tilt speed limit
