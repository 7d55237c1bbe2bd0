# Online camera-arm calibration (beyond the paper; grasp/include/vsgrasp/grasp/blocks/camera_arm_calibration.h):
# the systematic camera-arm error estimated from the gripper observations of VGG grasps, used by
# `vsgrasp session` and `vsgrasp ros --calibration`. Every field is required; values are the defaults.
online:
  arm_sigma_m: 0.0188              # m, range [0.0001, 1], per-axis std of the arm's non-repeatable error: robot.yaml's
                                   #   arm_position_error_m (3 cm) read as the mean error length (1.596 sigma), as the harsh world's arm
  run_correlation: 0.6             # range [0, 0.99], correlation of that error between two stations of one grasp (the small moves of an
                                   #   approach renew it only in part): 0.60 measured on the simulated harsh-world arm (79 stations of 10
                                   #   grasps, docs/calibration.md); set it from the arm's own repeatability tests on a real robot
  prior_translation_std_m: 0.10    # m, range [0.001, 10], prior std of the mount's translation error (a mount a few cm off)
  prior_rotation_std_deg: 1.5      # deg, range [0.01, 90], prior std per axis of the mount's turn: "a degree or two off" (a 2 deg turn about
                                   #   an unknown axis is 1.15 deg per axis; 1.5 leaves 3 deg turns within 2 std). The turn is weakly observable
                                   #   from the poses of a grasp, so this prior shapes it until many grasps spread over the table; 3 deg (the
                                   #   first setting) let the arm's noise turn the estimate 3-4 deg away (docs/results/2026-12-calibration.md)
  min_station_samples: 3           # range [1, 1000], a station (the gripper tracked while the arm rests after one command) counts with at
                                   #   least this many confident samples
  station_samples: 4               # range [1, 1000], >= min_station_samples, its last this many samples (the track settled) give its median
  trust_std_m: 0.012               # m, range [0.0001, 1], the estimate corrects the model only once its std at the workspace (largest axis)
                                   #   is below this: well under the arm's own error, so a trusted estimate never adds more than it removes
  outlier_gate: 3.0                # range [0.5, 100], a station whose residual exceeds this many stds is down-weighted (Huber), twice as many ignored: a mistracked gripper
  bump_gate_chi2: 16.27            # range [0.1, 1000], chi-square (3 dof) of a grasp's median station residual against the estimate above
                                   #   which the camera is taken to have moved and the estimate is reset (16.27: p = 0.001 when nothing moved;
                                   #   a false reset throws away every grasp but the last ones, a missed small bump costs VGG a correction)
  bump_window_runs: 2              # range [1, 100], the test also runs over this many last grasps together; a reset keeps them
  max_runs: 30                     # range [1, 100000], >= bump_window_runs, the estimate forgets grasps older than this many
  noise_min_stations: 12           # range [0, 100000], from this many stations on (~1.5 grasps) the arm's noise grows to the residuals' own
                                   #   scatter when that is larger (the reduced chi-square, at most 4 x arm_sigma_m): an arm worse than its
                                   #   specification. Never below it: the residuals show the scatter within grasps, not the part a grasp's stations
                                   #   share, which limits the estimate (scaled down, the paper world's covariance stopped covering the truth);
                                   #   0 = always arm_sigma_m
