# The paper world: simulated conditions consistent with what the paper states of
# its robot and its outcome definitions. Chosen with --world paper on `grasp`,
# `trials` and `sim arm-error`. Every field is required; values are the defaults.
#
# How the numbers were derived (paper sections I, V, VII):
# - "an accuracy of about 3 cm" (section V) and epsilon, "the maximal error" (section VI):
#   read as the bound nearly every move stays within, the way a robot's positional
#   figure is stated (ISO 9283: mean distance + 3 standard deviations of the attained
#   positions). For a 3-D Gaussian of per-axis std sigma, |e| is chi(3) with mean
#   1.596 sigma and std 0.673 sigma, so mean + 3 std = 3.616 sigma; 30 mm gives
#   8.3 mm, and with the drift below sigma = 7.7 mm measures 29.8 mm
#   (`vsgrasp sim arm-error --world paper --moves 2000 --seed 7`: mean 13.1 mm,
#   p90 20.3, max 30.4 with the clip below; 29.9 and max 36.3 with the earlier
#   4 cm clip). Until 2026-12-17 the figure was read as the p90 of |e|
#   (sigma 11.6 mm, mean 19.1 mm, mean + 3 std 43.5 mm): 10 % of moves beyond
#   3 cm is not "about 3 cm", and its NVGG at 0 mm failed 5 of 50 where the paper's
#   arm failed none. The harsh world keeps the mean reading (mean |e| = 30 mm).
# - epsilon, "the maximal error" of the arm (section VI), is the same 3 cm: the error
#   is clipped to that length, so no move misses by more (with sigma = 7.7 mm that is
#   3.9 sigma: the clip acts on about 0.4 % of moves). The paper profile's finger-space
#   margin is this epsilon (profiles/paper.yaml track.epsilon_m). Until 2026-12-18 both
#   were 4 cm, the length of the injected model error, which the paper never gives as
#   epsilon; with E1/E2 4 cm wide of the estimate, a 4 cm model error never took the
#   fingers out of them and the paper's 14 % "gripper lost" at 40 mm never happened.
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
  sigma_m: 0.0077                     # m, [0, 0.2], per-axis std of the fresh error at every move
  drift_step_m: 0.001                 # m, [0, 0.1], per-move step of the slow drift (bounded random walk)
  drift_max_m: 0.005                  # m, [0, 0.2], bound of the drift
  correlation_length_m: 0.15          # m, [0.001, 10], move length over which the error renews (rho = exp(-(d/L)^2))
  max_error_m: 0.030                  # m, [0, 1], the error vector is clipped to this length (epsilon; 0 = unbounded)
  seed: 1                             # [0, 2^31), error generator seed (a trial's seed is added)
judge:                                # how a trial's outcome is judged (the paper's definitions)
  touched_by: gripper                 # gripper | arm: what counts as touching the object before closing
  knock_over_fails: false             # bool, an object tilted or pushed past the limits below is "grasping failed" (paper: no, lifted = success)
  max_tilt_rad: 0.35                  # rad, (0, 3.15], axis tilt that counts as knocked over (used only with knock_over_fails)
  max_push_m: 0.06                    # m, (0, 1], base push that counts as knocked over (used only with knock_over_fails)
