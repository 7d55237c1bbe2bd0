# The paper world: simulated conditions consistent with what the paper states of
# its robot and its outcome definitions. Chosen with --world paper on `grasp`,
# `trials` and `sim arm-error`. Every field is required; values are the defaults.
#
# How the numbers were derived (paper sections I, V, VII):
# - "an accuracy of about 3 cm": read as the error most moves stay within, i.e.
#   the 90th percentile of the error length. For a 3-D Gaussian of per-axis std
#   sigma, |e| has a chi(3) distribution whose p90 is 2.50 sigma; 30 mm / 2.50
#   = 12 mm, minus the drift's share (below), gives sigma = 11.6 mm. Mean |e| is
#   then 1.596 sigma = 18.5 mm (measured with drift: `vsgrasp sim arm-error
#   --world paper`).
# - epsilon = 4 cm is "the maximal error" of the arm (the margin of the finger
#   spaces E1/E2): the error is clipped to that length, so no move misses by more
#   (p99.7 of the unclipped Gaussian is 3.4 sigma = 40 mm: the clip rarely acts).
# - "not repeatable": the fresh error renews over moves as in the harsh world;
#   a small drift (1 mm steps, bounded at 5 mm) models the slow part.
# - outcomes (section VII): an object lifted is a success, whatever happened to
#   it before; "object touched" means contact between the gripper and the object
#   before the gripper closes. So only the gripper's contacts count and a pushed
#   or tilted object is not a failure by itself (it fails only if it is then not
#   held or not lifted).
# - the gripper: the same simulated gripper as the harsh world (110 mm opening,
#   20 mm slack per side on the 70 mm bottle); the paper gives no other figure.
arm_error:                            # the low-accuracy arm
  sigma_m: 0.0116                     # m, [0, 0.2], per-axis std of the fresh error at every move
  drift_step_m: 0.001                 # m, [0, 0.1], per-move step of the slow drift (bounded random walk)
  drift_max_m: 0.005                  # m, [0, 0.2], bound of the drift
  correlation_length_m: 0.15          # m, [0.001, 10], move length over which the error renews (rho = exp(-(d/L)^2))
  max_error_m: 0.040                  # m, [0, 1], the error vector is clipped to this length (epsilon; 0 = unbounded)
  seed: 1                             # [0, 2^31), error generator seed (a trial's seed is added)
judge:                                # how a trial's outcome is judged (the paper's definitions)
  touched_by: gripper                 # gripper | arm: what counts as touching the object before closing
  knock_over_fails: false             # bool, an object tilted or pushed past the limits below is "grasping failed" (paper: no, lifted = success)
  max_tilt_rad: 0.35                  # rad, (0, 3.15], axis tilt that counts as knocked over (used only with knock_over_fails)
  max_push_m: 0.06                    # m, (0, 1], base push that counts as knocked over (used only with knock_over_fails)
