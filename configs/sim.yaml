# Simulation (MuJoCo) of the work cell. Every field is required; values are defaults.
scene: sim/grasp_scene.xml            # MJCF file, relative to configs/
camera: rgbd                          # MJCF camera name of the RGB-D sensor
placement:                            # where a trial puts the object (paper: inside a 20 cm circle)
  centre_m: [0.60, 0.0]               # m, range [-5, 5], circle centre on the table (base frame x, y)
  diameter_m: 0.20                    # m, range [0, 2], circle diameter
  table_height_m: -0.05               # m, range [-2, 2], table top z in the base frame
  park_m: [3.0, 1.0, -0.75]           # m, range [-50, 50], where the unused objects wait (out of view)
database_all_objects: true            # bool, a trial's reference database holds every object's references (the paper: 50 frames of each of five objects; the task names its target), false: the target's only
distractors:                          # --distractors N (beyond the paper): other objects of the set on the table
  ring_m: 0.20                        # m, range [0.01, 2], they stand within this of the placement circle's edge (never touching the circle)
  corridor_half_width_m: 0.12         # m, range [0, 1], and at least this (+ their radius) from the line from the arm's base to the target: the approach comes along it (gripper 0.13 m wide)
sensor:                               # the depth sensor model applied to the rendered depth
  model: structured_light             # structured_light (Asus Xtion PRO LIVE, the paper's sensor) | active_stereo (Intel RealSense D4xx-like)
  rate_hz: 30                         # Hz, range [0.1, 1000], frame rate
  structured_light:                   # Asus Xtion PRO LIVE depth model
    min_range_m: 0.5                  # m, range [0, 100], nearer surfaces give no depth
    max_range_m: 3.5                  # m, range [0, 100], farther surfaces give no depth
    baseline_m: 0.075                 # m, range [0.001, 1], IR projector to IR camera (shadows, disparity)
    subpixel: 8                       # range [1, 1024], disparity steps per pixel (quantisation)
    noise_coeff_per_m: 1.425e-3       # 1/m, range [0, 1], sigma_z = this * z^2 (Khoshelham and Elberink 2012)
    shadows: true                     # bool, no depth where the projector cannot see
    quantise: true                    # bool, quantise depth through the disparity
  active_stereo:                      # RealSense D415/D435-like active stereo (left IR camera = depth frame, right one baseline_m along +x)
    min_range_m: 0.25                 # m, range [0, 100], nearer gives no depth (~ f b / 126 px, the D4xx disparity search range, at the sim's f = 579 px)
    max_range_m: 4.0                  # m, range [0, 100], > min_range_m, farther gives no depth
    baseline_m: 0.050                 # m, range [0.001, 1], left to right IR camera (D415/D435: ~50 mm)
    subpixel: 32                      # range [1, 1024], disparity steps per pixel (D4xx: 1/32 px)
    disparity_noise_px: 0.08          # range [0, 10], px RMS, sub-pixel disparity noise on well-textured surfaces (sigma_z = z^2 * this / (f b))
    low_texture_gain: 1.5             # range [1, 100], sigma_d multiplier on a textureless surface lit by the projector only (0.12 px: between Intel's typical ~0.1 px on a flat wall and its 2 %-at-2 m RMS bound, ~0.2 px; 1 = texture-blind)
    texture_ref_grey_per_px: 6.0      # range [0.01, 255], 8-bit grey levels per px, RMS colour-image gradient over the window above which a surface counts as well textured
    correlated_noise_px: 0.03         # range [0, 10], px RMS, smooth disparity offset (waviness of flat surfaces; 0 = off)
    correlation_length_px: 24         # px, range [1, 1000], Gaussian correlation length of that offset
    window_px: 7                      # px, range [1, 31], block-matching window: the foreground bleeds window_px / 2 px over depth jumps (1 = no edge fattening)
    jump_disparity_px: 1.0            # px, range [0.01, 100], disparity step that counts as a depth jump for edge fattening
    holes: true                       # bool, no depth where the right camera cannot see (left of occluding edges, the left border)
    quantise: true                    # bool, quantise the disparity to 1/subpixel px
pan_tilt_home_rad: [-0.67, 0.68]      # rad, range [-3.2, 3.2], pan and tilt at the start of a trial (tilt > 0 looks down; pan -0.67 faces the placement circle)
arm:                                  # the simulated arm's servo loop
  max_joint_speed_rad_s: 1.0          # rad/s, range [0.01, 10], speed of every joint's set-point towards its command
  gravity_compensation: true          # bool, the controller cancels gravity on the links (no sag)
  elbow_preference_gain: 0.05         # range [0, 0.5], rad per m per IK iteration, null-space step moving the elbow along elbow_away (0 = off)
  elbow_away: [0.0, -1.0, 0.0]        # range [-1, 1], base-frame direction, away from the camera mast (the forearm hid the fingers otherwise)
  joint_limit_gain: 0.05              # range [0, 0.5], rad per IK iteration at a joint limit, null-space step back from it (0 = off); a joint on its limit stalls the IK short of reachable poses
  joint_limit_margin_rad: 0.3         # rad, range [0.01, 1], distance from a joint limit where that step starts (it grows linearly to the limit)
  blend_distance_m: 0.05              # m, range [0, 0.2], a pose requested mid-move within this of the running move's goal (and 0.05 rad) bends the rest of that move instead of starting a new line from the set-point (0 = never)
  urdf: robot/arm.urdf                # the controller's nominal kinematics (forward/inverse, straight-line waypoints), relative to configs/; MuJoCo stays the physical truth
  # rad, range [-3.2, 3.2], j1..j7 at the start of a trial (gripper open at (0.40, -0.20, 0.25) m pointing along +x, in view of the camera).
  # The wrist's branch with j5 far from its limits (j5 - pi, -j6, j7 + pi of the same pose): from the other one
  # (j5 = 2.461, 0.14 rad from its limit) the forearm roll wound onto its limit and the arm flipped its wrist in
  # joint space on the last move to the grasp, sweeping the hand ~9 cm off its line (test:
  # SimArm.FromHomeTheApproachesAcrossThePlacementCircleStayOnTheirLines).
  home_rad: [-1.509, 0.433, 1.085, 2.145, -0.681, -0.724, 1.695]
pan_tilt_max_speed_rad_s: 2.0         # rad/s, range [0.01, 20], pan and tilt set-point speed
# The arm error model and the judge are the world's: configs/worlds/NAME.yaml (--world).
