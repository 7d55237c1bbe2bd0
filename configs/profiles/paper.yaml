# Method profile "paper": the paper's method as written (sections VI-VII), for comparison with ours (vsgrasp.yaml).
# A profile holds only the switches between the two; everything else comes from the other configs.
# Every field is required (loader: grasp/src/method_profile.cpp).
name: paper                           # text, recorded in the run and in results.json / report.md
track:                                # the gripper track (VGG), paper section VI
  finger_spaces: at_estimate          # at_estimate (paper: E1/E2 at the controller's gripper estimate, margin epsilon = track.epsilon_m) | shifted_by_offset (ours: ... moved by the last tracked offset, track minus estimate)
  search_margin: constant             # constant (paper: epsilon) | growing (ours: fingers unseen longer than grasp.yaml track.unseen_before_search_s, the margin grows by perception.yaml gripper.search_growth_m_s up to max_search_margin_m)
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
