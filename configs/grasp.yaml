# The grasp task (paper sections VI and VII). Every field is required; the values here are the defaults
# (the one place they are written: the C++ structs hold none).
detection_timeout_s: 30.0             # s, range [0.1, 3600], no reliable object estimate by then -> "object not detected"
arrival_timeout_s: 30.0               # s, range [0.1, 3600], gripper not at the grasp pose by then -> "gripper lost"
watchdog_s: 0.5                       # s, range [0.05, 60], no valid frame this long (dropped, frozen, late or without depth): the arm and the pan-tilt are stopped in that control step and the task ends "stopped by watchdog"; 0.5 s = 15 frames at 30 Hz (30 % dropped frames miss 15 in a row once in 7e7 frames)
frame_max_age_s: 0.25                 # s, range [0, 10], a frame whose stamp is older than the pan-tilt state read after it by more than this is late and not used (as one older than the last valid frame, or with its stamp)
faults: ""                            # fault injection of the simulated trials, through the driver interfaces (grasp/include/vsgrasp/grasp/fault_injection.h: e.g. "drop=0.3,freeze=0.01:1"); "" = none; `vsgrasp grasp/trials --faults SPEC` overrides it
workspace:                            # every pose commanded to the arm must have its grasp centre in this box (base frame), else the command is refused before it reaches the arm, as one out of reach, and counted (result.json workspace_violations)
  min_m: [0.10, -0.60, -0.04]         # m, range [-10, 10], lower corner x, y, z; z: 1 cm above the table top (sim.yaml table_height_m -0.05)
  max_m: [1.00, 0.60, 0.70]           # m, range [-10, 10], upper corner, above min_m on every axis; the arm reaches 0.90 m
approach:
  pre_grasp_distance_m: 0.12          # m, range [0, 0.5], first stop: this far back from the grasp pose along the approach
  pre_grasp_height_m: 0.08            # m, range [0, 0.5], the arm first comes this far above the pre-grasp stop, then down (0: straight in, no stop above)
  over_top_clearance_m: 0.0           # m, range [0, 0.5], 0 = off: else that first stop's grasp centre is at least this far above the object's top (the arm goes there in a straight line; 0.07 = the hand's 30 mm below its grasp centre + epsilon); off by default: docs/results/2026-12-grasp-campaigns.md
  palm_clearance_m: 0.012             # m, range [0, 0.1], object surface to palm: the axis is (radius + this) along the fingers
  grasp_height_fraction: 0.40         # range [0.05, 0.95], grasp centre height / object height (below the centre of mass)
  stop_spacing_m: 0.04                # m, range [0.005, 0.5], stops at most this far apart from the pre-grasp stop in: short moves keep the arm's error nearly the same
  # x the object's slack s = (opening - diameter) / 2, range [0, 100], 0 = off (stop_spacing_m all the way): in the enclosing
  # stretch (the last f_l - depth + radius of the approach, where the fingertips are past the object's near side) stops
  # are at most this x s apart (and never more than stop_spacing_m). Why: a move of length d renews the arm's error by
  # about sigma * sqrt(2) * d / L per axis (sigma ~ 19 mm for a 3 cm arm, L ~ 0.15 m the move length over which it
  # renews, configs/worlds/harsh.yaml); for that to stay within s at 2 std, d <= s * L / (2 sqrt(2) sigma) = 2.8 s.
  # Only the 100 mm coffee can (s 5 mm: 14 mm stops), the 90 mm detergent bottle (28 mm) and the 82 mm mug (39 mm)
  # get stops closer than stop_spacing_m. Only with stops along the approach (servo law stop_and_look; while_moving has none).
  enclosing_spacing_per_slack: 2.8
servo:                                # the visual correction of the approach; the law is the method profile's servo.law, its parameters its section below
  tolerance_m: 0.008                  # m, range [0.0005, 0.1], arrived at the grasp pose when |target - gripper| is below this
  waypoint_tolerance_m: 0.02          # m, range [0.0005, 0.2], same for the stops before it
  across_slack_fraction: 0.5          # x the object's slack, range [0.05, 1]: at the stops of the enclosing stretch (approach.enclosing_spacing_per_slack > 0) the seen error across the opening must also be within this x slack (coffee can: 2.5 mm) before the arm goes on or closes
  max_uncertainty_m: 0.015            # m, range [0.001, 1], Kalman position std above this: the arm stops and waits
  max_correction_m: 0.06              # m, range [0.001, 0.5], a single correction is clipped to this length
  reach_attempts: 3                   # range [1, 20], tries of a correction the arm refuses as out of reach, each half the last; then given up at this stop
  stop_and_look:                      # law stop_and_look (grasp/src/servo_laws/stop_and_look.cpp): corrections only at rest, at stops approach.stop_spacing_m apart
    gain: 0.8                         # range [0.01, 1], fraction of (target - visual gripper) added to the request per correction
    settle_frames: 4                  # frames, range [0, 100], after the arm comes to rest, before the next correction (VGG)
    max_corrections: 12               # range [1, 1000], corrections per stop before giving up on better ("gripper lost" at the timeout)
  while_moving:                       # law while_moving (grasp/src/servo_laws/while_moving.cpp): a correction every confident frame as the arm moves
    # s, range [0.01, 10], the correction follows the seen offset of the controller's estimate (estimate - track) as a
    # first-order filter of this time constant. Longer than the loop's delay (the Kalman track's response,
    # sqrt(measurement std / acceleration std) = 0.11 s with perception.yaml's values, plus about 0.1 s for the arm
    # to answer a cm-sized request), so the request does not chase the track's lag behind a fast move; 3 time
    # constants (1.5 s) are well within an approach.
    time_constant_s: 0.5
    # m/s, range [0, 1], the request leads the arm from the pre-grasp stop to the grasp at this speed, advancing only on
    # confident frames, so the correction acts along that move instead of after it; 0 = the grasp pose is requested at
    # once and the arm covers the 0.12 m in about 0.3 s, faster than the correction can follow. 0.08 m/s takes the
    # pre-grasp distance (approach.pre_grasp_distance_m) in 3 time constants (time_constant_s).
    approach_speed_m_s: 0.08
    resend_threshold_m: 0.001         # m, range [0, 0.05], a new request goes to the arm only when it differs from the last by more than this
  paper_proportional:                 # law paper_proportional (grasp/src/servo_laws/paper_proportional.cpp): the paper's "simple proportional
                                      #   action", every confident frame as the arm moves: request += gain x (target - where the seen gripper
                                      #   lands under the request); no filter, lead, clipping or waypoints
    # range [0.01, 1], fraction of the seen error added to the request per confident frame. The paper gives no value. 0.3 corrects
    # 1 - 1/e of an error in about 3 frames at 30 Hz (0.1 s), the Kalman track's response time (see while_moving): faster, the
    # request would follow the track's lag behind the moving arm; 1 would take each frame's error whole.
    gain: 0.3
    resend_threshold_m: 0.001         # m, range [0, 0.05], a new request goes to the arm only when it differs from the last by more than this
track:                                # the gripper track (VGG)
  unseen_before_search_s: 0.5         # s, range [0, 10], fingers unseen this long: search with a margin growing from epsilon (perception.yaml gripper.search_*)
close:
  margin_m: 0.010                     # m, range [0, 0.05], the gripper closes to (diameter - margin)
  time_s: 1.0                         # s, range [0.05, 30], closing time before the lift
lift:
  height_m: 0.15                      # m, range [0.01, 0.5], lift height (paper: 15 cm)
  success_height_m: 0.10              # m, range [0, 0.5], at most height_m: the object must have risen at least this (worlds whose
                                      #   judge.lift_success is risen, and a referee without a world, e.g. over ROS)
  hold_s: 1.0                         # s, range [0, 30], held up this long before the outcome is judged
  motion_timeout_s: 20.0              # s, range [0.1, 600], the lift is judged after this even if the arm has not come to rest
camera:
  focus: true                         # bool, the pan-tilt keeps the estimated gripper centred
  deadband_rad: 0.05                  # rad, range [0, 1], the pan-tilt moves only when the gripper is this far off the optical axis
