# The grasp task (paper sections VI and VII). Every field is required; values are defaults.
detection_timeout_s: 30.0             # s, no reliable object estimate by then -> "object not detected"; default 30
arrival_timeout_s: 30.0               # s, gripper not at the grasp pose by then -> "gripper lost"; default 30
approach:
  pre_grasp_distance_m: 0.12          # m, first stop: this far back from the grasp pose along the approach, [0, 0.5]; default 0.12
  pre_grasp_height_m: 0.08            # m, the arm first comes this far above the pre-grasp stop, then down, [0, 0.5]; default 0.08
  palm_clearance_m: 0.012             # m, object surface to palm: the axis is (radius + this) along the fingers, [0, 0.1]; default 0.012
  grasp_height_fraction: 0.40         # grasp centre height / object height (below the centre of mass), [0.05, 0.95]; default 0.40
servo:                                # proportional visual correction
  gain: 0.8                           # (0, 1], fraction of (target - visual gripper) added to the request per correction; default 0.8
  tolerance_m: 0.008                  # m, arrived at the grasp pose when |target - gripper| is below this; default 0.008
  waypoint_tolerance_m: 0.02          # m, same for the pre-grasp stop; default 0.02
  max_uncertainty_m: 0.015            # m, Kalman position std above this: the arm stops and waits; default 0.015
  settle_frames: 4                    # frames, after the arm comes to rest, before the next correction, [0, 100]; default 4
  max_correction_m: 0.06              # m, a single correction is clipped to this length; default 0.06
  max_corrections: 12                 # corrections per stop before giving up on better ("gripper lost" at the timeout), [1, 1000]; default 12
close:
  margin_m: 0.010                     # m, the gripper closes to (diameter - margin), [0, 0.05]; default 0.010
  time_s: 1.0                         # s, closing time before the lift; default 1.0
lift:
  height_m: 0.15                      # m, lift height (paper: 15 cm); default 0.15
  success_height_m: 0.10              # m, the object must have risen at least this, [0, height_m]; default 0.10
  hold_s: 1.0                         # s, held up this long before the outcome is judged; default 1.0
camera:
  focus: true                         # bool, the pan-tilt keeps the estimated gripper centred; default true
  deadband_rad: 0.05                  # rad, the pan-tilt moves only when the gripper is this far off the optical axis; default 0.05
