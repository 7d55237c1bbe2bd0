# The harsh world: the simulated conditions vsgrasp was developed in (before the
# paper world existed). Chosen with --world harsh (the default) on `grasp`,
# `trials` and `sim arm-error`. Every field is required; values are the defaults.
#
# Arm: "an accuracy of about 3 cm" read as the MEAN error length of an unbounded
# Gaussian (sigma 18.8 mm per axis: mean |e| = 1.596 sigma = 30 mm, p90 47 mm,
# max ~80 mm), beyond the paper's maximal error epsilon = 40 mm.
# Judge: any contact between an arm link and the object before closing counts as
# "touched", and an object knocked over or pushed away before the lift is a
# failed grasp even when it is then lifted.
arm_error:                            # the low-accuracy arm
  sigma_m: 0.0188                     # m, range [0, 0.2], per-axis std of the fresh error at every move
  drift_step_m: 0.002                 # m, range [0, 0.1], per-move step of the slow drift (bounded random walk)
  drift_max_m: 0.010                  # m, range [0, 0.2], bound of the drift
  correlation_length_m: 0.15          # m, range [0.001, 10], move length over which the error renews (rho = exp(-(d/L)^2); 1 cm keeps 99.6 %)
  max_error_m: 0                      # m, range [0, 1], the error vector is clipped to this length (0 = unbounded)
  orientation_error_deg: 2.0          # deg, range [0, 30], per-axis std of the fresh orientation error (a turn of the gripper basis, renewed
                                      #   with the position's; not clipped): at the fingertips, ~0.15 m from the wrist, 2 deg is ~5 mm
  seed: 1                             # range [0, 2147483647], error generator seed (a trial's seed is added)
camera:                               # the RGB-D camera's timing
  latency_s: 0.100                    # s, range [0, 2], exposure to delivery of a frame (frames are stamped with their exposure): 3 frame
                                      #   periods, the upper end of what structured-light sensors over USB and OpenNI show (60-100 ms)
compute:                              # how the physics advances while the controller computes (vsgrasp/sim/sim_clock.h)
  mode: measured                      # measured (as on a real robot: the physics advances by the wall time perception and control took) |
                                      #   free (lock-step: computing costs no time; reproducible). VSGRASP_SIM_COMPUTE=free|measured overrides it
  scale: 1.0                          # range [0.01, 100], measured: the physics advances by the wall time times this (1: this machine's speed)
judge:                                # how a trial's outcome is judged
  touched_by: arm                     # gripper | arm: what counts as touching the object before closing (arm: any arm link, gripper included)
  knock_over_fails: true              # bool, an object tilted or pushed past the limits below (before the lift) is "grasping failed"
  max_tilt_rad: 0.35                  # rad, range [0.001, 3.15], axis tilt that counts as knocked over
  max_push_m: 0.06                    # m, range [0.001, 1], base pushed farther than this on the table counts as knocked over
  lift_success: risen                 # held (paper: lifted when both fingers still hold it clear of the table, however high) | risen
                                      #   (ours: held, and risen at least grasp.yaml lift.success_height_m: a lift the arm cannot finish fails)
  off_table_m: 0.01                   # m, range [0, 0.5], held: clear of the table = risen more than this (used only with lift_success held)
