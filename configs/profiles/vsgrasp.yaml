# Method profile "vsgrasp": our method, every extension on (the default of `vsgrasp grasp` and `vsgrasp trials`).
# A profile holds only the switches between the paper's method as written (paper.yaml) and ours; everything
# else comes from the other configs. Every field is required (loader: grasp/src/method_profile.cpp).
name: vsgrasp                         # text, recorded in the run and in results.json / report.md
track:                                # the gripper track (VGG), paper section VI
  finger_spaces: shifted_by_offset    # at_estimate (paper: E1/E2 at the controller's gripper estimate, margin epsilon = track.epsilon_m) | shifted_by_offset (ours: ... moved by the last tracked offset, track minus estimate)
  search_margin: growing              # constant (paper: epsilon) | growing (ours: fingers unseen longer than grasp.yaml track.unseen_before_search_s, the margin grows by perception.yaml gripper.search_growth_m_s up to max_search_margin_m)
  arm_pose: at_exposure               # on_arrival (the arm's state as read when the frame is processed; not the paper's either, see paper.yaml) | at_exposure (ours and the paper's: the arm's estimated pose at the frame's stamp, interpolated from the states read: the finger spaces and the servo's offset pair a late frame with where the arm was when it was exposed)
  finger_position: seen_faces         # pixel_mean (paper: the average of the finger's remaining pixels) | seen_faces (ours: that mean less the offset of the faces the camera sees, and placed f_l/2 behind the seen tip: only the near faces and the tips are seen, so the plain mean sits ~4-5 mm towards the camera and towards the tips)
  epsilon_m: 0.040                    # m, range [0, 0.3], epsilon, the finger spaces' margin: replaces robot.yaml gripper.max_error_m (ours: 4 cm, the largest model error the campaigns inject; paper: the arm's 3 cm)
servo:                                # the approach's correction law, paper section VI
  law: stop_and_look                  # required, no default; its parameters: grasp.yaml servo.LAW. stop_and_look (ours: corrections only at rest, after servo.stop_and_look.settle_frames, at stops approach.stop_spacing_m apart) | while_moving (ours: every confident frame the request follows the seen offset through a first-order filter in time as the arm moves, leading it from the pre-grasp stop to the grasp) | paper_proportional (the paper's "simple proportional action": every confident frame, as the arm moves, request += gain x the seen error; nothing else). Every law stops and waits while the track's std exceeds servo.max_uncertainty_m
camera:                               # where the pan-tilt stands (paper section I: "above the basis of the arm")
  pan_axis_in_base_m: [-0.10, 0.55, 0.65]  # m, range [-5, 5], the pan joint in the arm's base frame: replaces robot.yaml pan_tilt.pan_axis_in_base_m, and the simulated cell moves its pan body and mast here (ours: 55 cm to the left of the arm, so the forearm does not hide the fingers)
  home: sim_yaml                      # sim_yaml (sim.yaml pan_tilt_home_rad) | facing_placement (computed: the pan and tilt that point the camera at sim.yaml placement.centre_m on the table, from this mount)
arm:                                  # the simulated arm
  elbow_preference: true              # bool, true (ours): the IK moves the elbow along sim.yaml arm.elbow_away (gain arm.elbow_preference_gain) | false (paper: plain damped least squares)
perception: {}                        # fields of perception.yaml this profile sets: none, ours are perception.yaml's own values (the paper
                                      #   profile lists every field where the paper's perception differs)
