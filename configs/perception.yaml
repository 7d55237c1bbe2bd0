# Perception parameters. Every field is required; the value written is the default.
roi:                                  # regions of interest from depth edges (paper §III)
  camera_profile: kinect_v1           # name in camera_profiles.yaml (its nominal noise is the fallback of noise_scaled thresholds);
                                      #   `--camera-profile NAME` overrides it
  depth_edges:
    k1_px: 3                          # px, range [1, 50], first-derivative kernel K(k1) = [-1, 0 x (2k1-1), 1]
    k2_px: 6                          # px, range [1, 50], second-derivative kernel K(k2)
    threshold_mode: noise_scaled      # fixed (paper: the three thresholds below at every depth) | depth_scaled (them x (z / 1 m)^2)
                                      #   | noise_scaled (per frame from the frame's own depth noise, see `noise`, x (z / 1 m)^2)
    jump_threshold_mm_per_px: 6.0     # mm/px, range [0.01, 1000], fixed / depth_scaled: |1st derivative| above it = depth jump (at 1 m when depth_scaled)
    convex_threshold_mm_per_px2: 0.20 # mm/px^2, range [0.001, 100], 2nd derivative above it = convex orientation change (at 1 m when depth_scaled)
                                      #   A cylinder of radius r has 2nd derivative z^2 / (f^2 r) > 0: keep this above it for the thinnest object (0.20 -> r > 1.8 cm at f = 525 px)
    concave_threshold_mm_per_px2: 0.10 # mm/px^2, range [0.001, 100], 2nd derivative below minus this = concave orientation change (object on a table); the paper uses one |D2| threshold (set both equal)
    use_creases: true                 # bool, detect surface-orientation edges (2nd derivative)
    jump_mask_margin_px: 1            # px, range [0, 32], 2nd-derivative edges are ignored within k2 + this of a jump edge, along the derivative
    crease_erosion_px: 3              # px, range [1, 63], odd square element eroding the 2nd-derivative edges, 1 = none
    contour_dilation_px: 3            # px, range [1, 63], odd square element closing the contours, 1 = none
    noise:                            # noise_scaled thresholds: multiples of the frame's depth noise, never below geometric floors.
                                      #   The noise is the robust std (1.4826 MAD) of the 2nd derivative on smooth surfaces (mostly the
                                      #   supporting plane), normalised to 1 m by (z / 1 m)^2; without enough samples, the camera profile's.
      jump_multiple: 8.0              # range [0.1, 1000], x the 1st derivative's noise
      convex_multiple: 6.0            # range [0.1, 1000], x the 2nd derivative's noise
      concave_multiple: 4.0           # range [0.1, 1000], x the 2nd derivative's noise
      max_surface_slant_deg: 72       # deg, range [10, 85], jump floor: a surface steeper than this to the image plane reads as a jump
                                      #   (1000 tan(slant) / f mm/px at 1 m); concave floor: a plane at this slant, 2 D1^2 / z
      min_cylinder_radius_m: 0.018    # m, range [0.001, 1], convex floor: a cylinder of radius r has D2 = (z / f)^2 / r, so thinner ones would break
                                      #   into crease stripes
      sample_stride_px: 8             # px, range [1, 64], noise samples every this many rows and columns (640x480: ~9600 D2 values, whose MAD is
                                      #   within ~2 % of the full image's)
      min_samples: 2000               # range [10, 10000000], fewer usable samples (no supporting plane in view): the camera profile's noise is used
  superpixels:
    connectivity: 4                   # 4, range [4, 8] | 8 neighbours
    restore_band_px: 5                # px, range [0, 32], grow superpixels back into the contour band through depth-continuous pixels, 0 = paper;
                                      #   half the band width (2 k1 + contour dilation) lets both sides meet
  support_plane:                      # cut objects the edges left attached out of the table's superpixel (not in the paper): a superpixel
                                      #   larger than size_filter.max_pixels that is mostly one plane loses its pixels standing in front of it
    enabled: true                     # bool, false = paper behaviour
    noise_multiple: 4.0               # range [0.1, 100], x the frame's white-equivalent depth noise sigma_z(z): farther in front of the plane = not table
    min_distance_m: 0.008             # m, range [0, 1], and at least this
    min_inlier_fraction: 0.5          # range [0.01, 1], fraction of the superpixel's points within that distance for it to be a plane
    ransac_iterations: 100            # range [1, 100000], plane hypotheses tried
  junction_split:                     # keep apart objects standing on or leaning against objects (not in the paper): local convexity
                                      #   (Stein et al. CVPR 2014) on a grid of surface patches inside each candidate superpixel; concave
                                      #   connections beyond the tolerance form a junction band that splits it (perception/junction_split.h)
    enabled: true                     # bool, false = paper behaviour
    patch_size_m: 0.02                # m, range [0.002, 0.2], patch width at the candidates' median depth z (square cells of this x f / z px)
    min_concave_angle_deg: 10         # deg, range [0, 89], concave connections whose normals differ by less are noise (LCCP's concavity tolerance)
    normal_noise_multiple: 2.0        # range [0, 100], and by more than this x the angle noise of two patches, 2 sqrt(12) sigma_z(z) / (s sqrt(N))
    min_concave_fraction: 0.5         # range [0.01, 1], two parts stay apart when at least this fraction of their common boundary is concave
    max_band_fraction: 0.35           # range [0, 1], a superpixel with more of its patches on concave connections is a concave surface
                                      #   (a bowl's inside) and is not split
    max_internal_concave_fraction: 0.2 # range [0, 1], and at most this fraction of the connections between its own patches concave (more: a
                                      #   concave surface such as a bowl's inside, which stays whole)
  part_merge:                         # join the parts of one object split by creases (not in the paper)
    enabled: true                     # bool, false = paper behaviour (every superpixel is a candidate alone)
    min_contact_px: 8                 # px, range [1, 100000], contact pixel pairs needed between two parts
    require_convex: true              # bool, merge only across convex connections (local convexity, Stein et al. CVPR 2014):
                                      #   (n1 - n2) . (x1 - x2) > 0 for patch centres x and camera-facing normals n; concave
                                      #   connections (object on table, box on box, objects touching) keep parts apart;
                                      #   false = by size alone
    chord_noise_multiple: 3.0         # range [0.1, 100], x the depth noise sigma_z(z): the depth profile between the two parts in front of the chord joining
                                      #   them by more = convex, behind it = concave (a groove between stacked objects with parallel sides);
                                      #   within it, the normals decide
    flat_angle_deg: 10                # deg, range [0, 85], connections whose normals differ by less count as convex (one surface, a noise crease)
    normal_span_px: 6                 # px, range [1, 32], normals from central differences over +- this, this far inside each part
    min_convex_fraction: 0.5          # range [0.01, 1], fraction of the judged contacts that must be convex
    across_jumps: false               # bool, also join parts separated by a depth jump of at most max_gap_m, by size alone (a mug's
                                      #   rim over its inside); an occluding edge usually separates objects
    max_gap_m: 0.10                   # m, range [0, 10], largest depth jump joined when across_jumps
  require_support: true               # bool, drop ROIs below the supporting plane or standing on nothing (not in the paper; false = paper)
  region_support:                     # what each ROI stands on (perception/region_support.h): the table's plane, another region's top,
                                      #   or a bottom hidden behind something nearer; heights from the supporting plane, the found
                                      #   large plane most ROIs stand on
    tolerance_m: 0.02                 # m, range [0, 1], a bottom this close to a plane or a region's top stands on it
    noise_multiple: 4.0               # range [0, 100], and at least this x the depth noise sigma_z(z) at the ROI's depth
    max_plane_tilt_deg: 20            # deg, range [0, 90], with the camera pose known: supporting planes are this close to horizontal
    probe_px: 4                       # px, range [1, 64], the bottom band is probed this far outside the ROI in the four image directions
    min_hidden_fraction: 0.5          # range [0, 1], this fraction of probes on missing depth or a nearer surface = bottom hidden (kept)
    max_flat_tilt_deg: 45             # deg, range [0, 90], a region whose thinnest direction is this close to vertical lies flat (a box
                                      #   lying across another, its bottom unseen): it also rests on a lower region it borders and hides
  size_filter:
    min_pixels: 300                   # px, range [1, 10000000], smaller superpixels are noise
    max_pixels: 60000                 # px, range [1, 10000000], larger ones are background (table, walls)
    axis: auto                        # auto (gravity when the camera pose is known, else PCA) | gravity | pca
    min_width_m: 0.03                 # m, range [0, 2], without a target object: graspable width range
    max_width_m: 0.25                 # m, range [0, 2]
    min_height_m: 0.04                # m, range [0, 2], without a target object: height range
    max_height_m: 0.45                # m, range [0, 2]
    width_tolerance: 0.35             # fraction, range [0, 0.99], with a target: width within diameter x (1 +- this)
    min_visible_height: 0.6           # fraction, range [0.01, 1], with a target: visible height at least height x this (tolerates a hidden cap or partial occlusion)
    height_tolerance: 0.25            # fraction, range [0, 10], with a target: height at most height x (1 + this)
features:                             # local features on each ROI's 2D projection (paper §IV)
  detector: surf                      # surf | sift | orb | akaze (OpenCV's free ones, for comparison)
  hessian_threshold: 400              # range [0, 1000000], SURF Hessian determinant threshold, 8-bit intensity units
  octaves: 4                          # range [1, 8], SURF octaves
  octave_layers: 2                    # range [1, 8], SURF layers searched per octave (sizes per octave = this + 2, the paper: 2)
  extended: false                     # bool, SURF 128-float descriptors instead of 64
  upright: false                      # bool, U-SURF: no orientation (faster, not rotation invariant)
  upsample: true                      # bool, SURF on the image doubled (linear interpolation) from an octave below the first (Lowe's
                                      #   first octave -1): small ROIs get 2-3x the keypoints, for ~4-6x SURF time; false = the paper's SURF.
                                      #   Stored in the reference database, whose setting `detect` follows; SIFT doubles by itself, ORB/AKAZE ignore it
  max_features: 1000                  # range [0, 1000000], ORB / SIFT feature budget per image, 0 = unlimited (SIFT)
matching:                             # features of an ROI against one reference (paper §IV)
  ratio: 0.7                          # range [0.01, 1], Lowe's ratio test on the 2 nearest neighbours; 0.8 lets ~25 chance matches per unrelated reference through and costs a RANSAC each
  check_laplacian: true               # bool, SURF: match only keypoints of equal Laplacian sign
  ransac_reprojection_px: 3.0         # px, range [0.1, 50], RANSAC inlier distance for the homography
  min_inliers: 8                      # range [4, 10000], homography inliers needed for a detection (the quality index q)
  kd_trees: 1                         # range [1, 64], FLANN randomised kd-trees (float descriptors); references hold ~100 features, where one tree is 2x faster than four
  checks: 32                          # range [1, 100000], FLANN leaves checked per query
  max_scale_ratio: 4.0                # range [1, 100], homography sanity: local scale within [1/this, this]
  max_anisotropy: 3.0                 # range [1, 100], homography sanity: max ratio of the singular values of its Jacobian (shear)
  homography_sanity: true             # bool (beyond the paper), a homography is a detection only if not mirrored and its local scale and
                                      #   shear are within the two bounds above; false = the paper: any homography RANSAC finds with min_inliers
  hough_precheck: true                # bool (beyond the paper), Lowe's Hough pre-check: RANSAC only when some 30 deg x 1 octave cell pair of
                                      #   the matches' rotation and scale holds min_inliers votes (most unrelated references skip it); false = RANSAC always
database:                             # probabilistic database of references (paper §IV)
  mode: probabilistic                 # probabilistic (K random references per frame) | all (every reference, the baseline)
  subset_size: 5                      # K, range [1, 100000], random draws per frame (each reference at most once, so often fewer; the paper's figure draws 5)
  min_weight_factor: 0.1              # m, range [0, 0.999] = this / n (n references): the smallest weight
  max_weight_factor: 20               # range [1.001, 1000000], M = min(1, this / n): the largest weight, > 1
  gain_success: 0.3                   # Gs, range [1e-06, 0.999999], learning rate towards M when a picked reference matched an ROI
  gain_failure: 0.04                  # Gf, range [1e-06, 0.999999], learning rate towards m when it matched none
  detections_per_roi: every_reference # every_reference (beyond the paper: each drawn reference an ROI matches is a position-filter entry)
                                      #   | best_reference (the paper's reading: one entry per ROI and frame, its match with the most inliers)
  compete_other_objects: true         # bool (beyond the paper), an ROI that matches one reference of each other object in the database (drawn at random per frame) with at least as many inliers as its best match of the target gives no detection: it is that other object
  roi_margin_px: 16                   # px, range [0, 512], context kept around each ROI's box when computing its features
position_filter:                      # outlier-rejecting object position filter (paper §V)
  capacity: 10                        # l, range [1, 10000], last detections kept
  rejected: 2                         # j, range [0, 9999], at most capacity - 1: entries removed as outliers
  alpha: 100.0                        # 1/s, range [1e-09, 1000000000], gain in Q(F)
  max_q: 0.02                         # m, range [1e-12, 1000000000], Q(F') at or below this is reliable (Q is an error: weighted mean distance x recency / alpha)
  min_entries: 6                      # range [1, 10000], at most capacity - rejected: entries F' needs before it can be reliable
  min_age_s: 0.0333                   # s, range [1e-06, 10], floor of T - t_i so a detection from this instant has a finite weight
gripper:                              # gripper tracking (paper §VI)
  max_intensity: 60                   # 0..255, range [0, 255], colour test: a finger pixel has max(R, G, B) <= this (black fingers)
  min_finger_pixels: 25               # px, range [1, 100000], the largest superpixel of a finger space must have at least this many, >= 1
  finger_distance_tolerance_m: 0.025  # m, range [0.001, 0.2], two fingers farther than this from the expected distance g_w -> failure
  measurement_std_m: 0.006            # m, range [0.0001, 0.2], Kalman: per-axis std of a gripper measurement
  acceleration_std_m_s2: 0.5          # m/s^2, range [0.001, 100], Kalman: white-acceleration process noise
  failure_inflation: 1.5              # range [1, 100], Kalman: covariance multiplied by this on a failed detection, >= 1
  initial_std_m: 0.05                 # m, range [0.001, 1], Kalman: position std when started from the arm controller's estimate
  # Search while the fingers are unseen (an extension of the paper's fixed margin epsilon):
  search_growth_m_s: 0.03             # m/s, range [0, 1], the finger-space margin grows from epsilon by this per second unseen
  max_search_margin_m: 0.08           # m, range [0.001, 0.5], up to this; wider than epsilon only both fingers at the expected distance count
