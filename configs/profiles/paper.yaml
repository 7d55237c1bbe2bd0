# Method profile "paper": the paper's method as written (sections VI-VII), for comparison with ours (vsgrasp.yaml).
# A profile holds only the switches between the two; everything else comes from the other configs.
# Every field is required (loader: grasp/src/method_profile.cpp).
name: paper                           # text, recorded in the run and in results.json / report.md
track:                                # the gripper track (VGG), paper section VI
  finger_spaces: at_estimate          # at_estimate (paper: E1/E2 at the controller's gripper estimate, margin epsilon = track.epsilon_m) | shifted_by_offset (ours: ... moved by the last tracked offset, track minus estimate)
  search_margin: constant             # constant (paper: epsilon) | growing (ours: fingers unseen longer than grasp.yaml track.unseen_before_search_s, the margin grows by perception.yaml gripper.search_growth_m_s up to max_search_margin_m)
  # on_arrival (the arm's state as read when the frame is processed) | at_exposure (the arm's estimated pose at the frame's
  # stamp, interpolated from the states read: a frame late by the camera's latency is paired with where the arm was when it
  # was exposed). The paper gives no timing, but it stamps every measurement ("a timestamp is associated with each result",
  # section V) and its filters run on the stamps; and its system worked with a real camera's latency. Read on arrival, the
  # paper's law cannot converge under the paper world's 67 ms: 0/50 VGG at 0 mm, 5/50 at 40 mm, nearly all "gripper lost"
  # (measured, docs/results/2026-12-grasp-campaigns.md), a reading its results rule out. So at_exposure, as ours.
  arm_pose: at_exposure
  finger_position: pixel_mean         # pixel_mean (paper: "the position of the finger is calculated as the average of the remaining pixels") | seen_faces (ours: the mean corrected for the faces the camera sees, and placed f_l/2 behind the seen tip)
  # m, range [0, 0.3], epsilon: the margin of the finger spaces E1/E2 (paper section VI, "the maximal error of the arm");
  # replaces robot.yaml gripper.max_error_m. Paper: the arm's "accuracy of about 3 cm" (section V), the same bound
  # the paper world gives its arm. The 4 cm injected model error is on top of it, beyond what E1/E2 allow for.
  epsilon_m: 0.030
servo:                                # the approach's correction law, paper section VI
  law: paper_proportional             # required, no default; its parameters: grasp.yaml servo.LAW. paper_proportional (the paper: "a correction is applied to the requested position using a simple proportional action" while the uncertainty is below the threshold: every confident frame, as the arm moves, request += gain x the seen error; nothing else) | while_moving (ours: the same correction through a first-order filter in time, clipped, the request leading the arm from the pre-grasp stop to the grasp) | stop_and_look (ours: corrections only at rest, after servo.stop_and_look.settle_frames, at stops approach.stop_spacing_m apart). Every law stops and waits while the track's std exceeds servo.max_uncertainty_m ("if the uncertainty is too high, then the gripper stops and waits")
camera:                               # where the pan-tilt stands (paper section I: "the sensor is placed above the basis of the arm")
  pan_axis_in_base_m: [-0.10, 0.0, 0.65]   # m, range [-5, 5], the pan joint in the arm's base frame: replaces robot.yaml pan_tilt.pan_axis_in_base_m, and the simulated cell moves its pan body and mast here (paper: above the arm's base; 10 cm behind it, as our mast, so the mast clears the turning shoulder)
  home: facing_placement              # sim_yaml (sim.yaml pan_tilt_home_rad) | facing_placement (computed: the pan and tilt that point the camera at sim.yaml placement.centre_m on the table, from this mount)
arm:                                  # the simulated arm
  # bool: true: the IK moves the elbow along sim.yaml arm.elbow_away (gain arm.elbow_preference_gain) | false: plain damped
  # least squares. The paper does not describe its arm's controller, only that its camera above the base saw the gripper;
  # ours with plain least squares raises the elbow into that camera's line of sight to the hand (the forearm hides the
  # fingers at the grasp) and, near the base, flips the arm between stops. So the paper profile keeps the preference:
  # the arm's redundancy is the cell's, not the method's (README ablation: the effect of false).
  elbow_preference: true
# Fields of perception.yaml set to the paper's perception as written (sections III-V); ours are perception.yaml's own values,
# which the vsgrasp profile leaves as they are. Each key is a perception.yaml field (its unit and range are documented there).
perception:
  # Section III: "Using a threshold on the absolute value of the first derivative ... [and on] the second derivative": fixed thresholds,
  # one on |D2|. The paper gives no values. These are what our noise model (perception.yaml roi.depth_edges.noise) gives for the paper's
  # sensor, a Kinect v1 (camera_profiles.yaml kinect_v1, sigma_z 2.0 mm at 1 m, f 525 px), at 1 m, then held at every depth:
  #   jump: the 72 deg slant floor, 1000 tan(72 deg) / 525 = 5.9 mm/px (perception.yaml's fixed 6.0 is kept);
  #   |D2|: concave 4 sigma_d2 = 4 x 2.0 x 2 / 72 = 0.22 mm/px^2, convex 6 sigma_d2 = 0.33. One threshold for both signs: the concave
  #   one, the smallest that finds the object-table crease (what the paper uses D2 for, its Fig. 2 row 150) above the noise; it is
  #   above 0.20, which keeps the front of a cylinder of radius >= 1.8 cm free of creases. (0.33 for both finds no object-table crease
  #   in the simulated database frames: no reference could be built, measured.) Ours: noise_scaled (per frame, from its measured
  #   noise, x (z / 1 m)^2), two signed thresholds.
  roi.depth_edges.threshold_mode: fixed
  roi.depth_edges.convex_threshold_mm_per_px2: 0.22    # ours (fixed mode): 0.20
  roi.depth_edges.concave_threshold_mm_per_px2: 0.22   # = the convex one: one threshold on |D2|; ours (fixed mode): 0.10
  roi.superpixels.restore_band_px: 0                    # "a floodfill algorithm" on the pixels off the contours; ours: 5, regrown into the band
  roi.support_plane.enabled: false                      # not in the paper; ours: objects cut out of the table's superpixel
  roi.junction_split.enabled: false                     # not in the paper; ours: stacked objects kept apart (local convexity)
  roi.part_merge.enabled: false                         # not in the paper; ours: parts split by creases joined across convex connections
  roi.require_support: false                            # not in the paper; ours: ROIs standing on nothing dropped
  # Section IV: "each reference consists of a set of SURF features computed in a ROI": SURF on the ROI as it is. Ours: on the ROI
  # upsampled x2 (an octave below the first), for small ROIs.
  features.upsample: false
  matching.homography_sanity: false                     # a detection is enough inliers (the paper); ours: also a plausible scale and shear
  matching.hough_precheck: false                        # ours: RANSAC skipped when the matches disagree on rotation and scale
  database.compete_other_objects: false                 # not in the paper; ours: an ROI matching another object as well is that object
  database.detections_per_roi: best_reference           # one filter entry per ROI and frame; ours: one per reference it matches
  # Section V: F' and Q(F') alone decide; ours: at least min_entries entries before the position can be reliable.
  position_filter.min_entries: 1
