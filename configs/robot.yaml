# Nominal robot model (what the controller believes). Frames: `base` is the
# arm's base, x forward, y left, z up. All fields required; values are defaults.
name: iarm_on_platform              # text
arm:
  dof: 7                            # joints, [6, 7]
  reach_m: 0.90                     # m, [0.1, 3]
  position_error_m: 0.030           # m, non-repeatable end-effector error, [0, 0.2]
gripper:                            # paper Eq. (FingerPosWithMargin)
  width_m: 0.130                    # m, g_w: distance between finger centres, fully open
  finger_width_m: 0.020             # m, f_w
  finger_thickness_m: 0.015         # m, f_t
  finger_length_m: 0.060            # m, f_l
  max_opening_m: 0.110              # m, inner opening fully open
  max_error_m: 0.040                # m, [0, 0.3], epsilon: margin of the finger spaces E1/E2 where no method profile applies (vsgrasp view); grasp, trials and ros use the profile's track.epsilon_m
pan_tilt:
  pan_axis_in_base_m: [-0.10, 0.55, 0.65] # m, the pan joint on its (vertical) axis, 55 cm left of the arm
  tilt_height_m: 0.05               # m, tilt axis above the pan joint, [0, 1]
  camera_in_tilt_m: [0.03, 0.0, 0.04]     # m, optical centre in the tilt frame
  pan_min_rad: -1.57                # rad
  pan_max_rad: 1.57                 # rad
  tilt_min_rad: -0.50               # rad (positive tilt looks down)
  tilt_max_rad: 1.30                # rad
  max_speed_rad_s: 2.0              # rad/s, [0.01, 20]
