# The paper world: simulated conditions consistent with what the paper states of
# its robot and its outcome definitions. Chosen with --world paper on `grasp`,
# `trials` and `sim arm-error`. Every field is required; values are the defaults.
#
# What the numbers stand for (paper sections V-VII):
# - arm error: "an accuracy of about 3 cm" read as the bound nearly every move stays
#   within (ISO 9283: mean + 3 std of the error length; for a 3-D Gaussian of per-axis
#   std sigma that is 3.616 sigma), so sigma = 7.7 mm with a small drift; the error is
#   clipped at epsilon, "the maximal error" of the arm, the same 3 cm (profiles/paper.yaml
#   track.epsilon_m).
# - judge: a lifted object is a success, whatever happened to it before; "object touched"
#   is contact between the gripper and the object before it closes; "lifting failed" is
#   only an object that falls while lifted, not a lift lower than grasp.yaml's 10 cm.
# - gripper: the simulated one of robot.yaml, as in the harsh world (the paper gives none).
# How these were chosen, with the measurements: docs/results/2026-12-grasp-campaigns.md
# ("The paper world's arm", "epsilon and the finger position of the paper profile").
arm_error:                            # the low-accuracy arm
  sigma_m: 0.0077                     # m, range [0, 0.2], per-axis std of the fresh error at every move
  drift_step_m: 0.001                 # m, range [0, 0.1], per-move step of the slow drift (bounded random walk)
  drift_max_m: 0.005                  # m, range [0, 0.2], bound of the drift
  correlation_length_m: 0.15          # m, range [0.001, 10], move length over which the error renews (rho = exp(-(d/L)^2))
  max_error_m: 0.030                  # m, range [0, 1], the error vector is clipped to this length (epsilon; 0 = unbounded)
  orientation_error_deg: 0            # deg, range [0, 30], per-axis std of the fresh orientation error (a turn of the gripper basis):
                                      #   none, the paper states its arm's accuracy as a position only ("about 3 cm")
  seed: 1                             # range [0, 2147483647], error generator seed (a trial's seed is added)
camera:                               # the RGB-D camera's timing (the paper's Asus Xtion PRO LIVE over OpenNI; the paper gives no figure)
  latency_s: 0.067                    # s, range [0, 2], exposure to delivery of a frame (stamped with its exposure): two frame periods at 30 Hz
compute:                              # how the physics advances while the controller computes (vsgrasp/sim/sim_clock.h)
  mode: measured                      # measured (the physics advances by the wall time perception and control took) | free (lock-step,
                                      #   reproducible). VSGRASP_SIM_COMPUTE=free|measured overrides it
  scale: 2.0                          # range [0.01, 100], the wall time is multiplied by this: the paper's "Intel i3-2310M (2.1 GHz, Dual-core)"
                                      #   laptop (2011, Sandy Bridge, no turbo) read as half the speed per thread of a 2020s x86 core
                                      #   (single-thread benchmark ratings ~1000 against ~2000-2500); a reading, relative to the machine that runs
judge:                                # how a trial's outcome is judged (the paper's definitions)
  touched_by: gripper                 # gripper | arm: what counts as touching the object before closing
  knock_over_fails: false             # bool, an object tilted or pushed past the limits below is "grasping failed" (paper: no, lifted = success)
  max_tilt_rad: 0.35                  # rad, range [0.001, 3.15], axis tilt that counts as knocked over (used only with knock_over_fails)
  max_push_m: 0.06                    # m, range [0.001, 1], base push that counts as knocked over (used only with knock_over_fails)
  lift_success: held                  # held (paper: "the object falls while trying to lift it" is the only lifting failure: lifted when
                                      #   both fingers still hold it clear of the table, however high) | risen (also risen at least
                                      #   grasp.yaml lift.success_height_m)
  off_table_m: 0.01                   # m, range [0, 0.5], held: clear of the table = risen more than this (a resting object moves < 1 mm)
