# Depth sensors the ROI stage knows by name (`--camera-profile NAME`, perception.yaml roi.camera_profile).
# With noise_scaled thresholds the ROI stage measures each frame's depth noise itself; a profile only
# supplies what a frame cannot: the nominal noise when the frame shows no supporting plane to measure it
# on, the native depth grid (for re-organising point lists) and the working range.
# Every field is required. Units: mm, px, m.
#   name                  text, one word, unique
#   technology            structured_light | active_stereo | passive_stereo
#   depth_noise_mm_at_1m  mm, range [0.01, 100], white-equivalent depth noise at 1 m as `vsgrasp segment` reports it
#                         (sigma_z); all three technologies triangulate, so the noise grows as z^2
#   width_px, height_px   px, range [16, 8192], native depth image size
#   fx_px, fy_px          px, range [1, 100000], focal lengths of the depth image
#   cx_px, cy_px          px, range [-100000, 100000], principal point
#   min_range_m, max_range_m  m, range [0, 100], nearer / farther surfaces give no depth; max_range_m > min_range_m
profiles:
  # Kinect v1 / Asus Xtion PRO LIVE (PrimeSense): a projected speckle pattern matched by a 9x9-ish
  # correlation window; disparity in 1/8 px steps, so depth comes in visible steps that grow with z^2
  # (~2.9 mm at 1 m); noise smooth over the window (spatially correlated); holes in the projector's
  # shadow beside occluding edges. Khoshelham & Elberink (2012): sigma_z = 1.425e-3 z^2 (z in m).
  - name: kinect_v1
    technology: structured_light
    depth_noise_mm_at_1m: 2.0
    width_px: 640
    height_px: 480
    fx_px: 525.0
    fy_px: 525.0
    cx_px: 319.5
    cy_px: 239.5
    min_range_m: 0.5
    max_range_m: 4.0
  # RealSense D415/D435 (active stereo, 50-55 mm baseline, IR dot projector): disparity in 1/32 px
  # steps with ~0.08 px RMS subpixel noise (sigma_z = z^2 sigma_d / (f b), ~2.6 mm at 1 m at f = 615 px),
  # more on dark or untextured surfaces where the projector pattern is weak; high-frequency "bumpy" noise
  # on flat surfaces (which draws spurious creases at thresholds tuned for a Kinect); foreground
  # fattening of a few px across edges (block matching) and holes on the left of near objects (seen by
  # one imager only).
  - name: realsense_d4xx
    technology: active_stereo
    depth_noise_mm_at_1m: 3.0
    width_px: 640
    height_px: 480
    fx_px: 615.0
    fy_px: 615.0
    cx_px: 319.5
    cy_px: 239.5
    min_range_m: 0.2
    max_range_m: 6.0
  # A passive (textured) stereo rig, e.g. the stereo frames of PCL's test data
  # (table_scene_mug_stereo_textured): depth only where the scene has texture, far larger and
  # patchier noise than the active sensors, wide holes on untextured surfaces.
  - name: textured_stereo
    technology: passive_stereo
    depth_noise_mm_at_1m: 8.0
    width_px: 640
    height_px: 480
    fx_px: 525.0
    fy_px: 525.0
    cx_px: 319.5
    cy_px: 239.5
    min_range_m: 0.3
    max_range_m: 5.0
