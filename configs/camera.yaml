# RGB-D camera: Asus Xtion PRO LIVE at VGA (the paper's sensor).
# Every field is required; the value written here is the default.
name: xtion_pro_live            # text
intrinsics:
  width_px: 640                 # px, range [16, 8192], image width
  height_px: 480                # px, range [16, 8192], image height
  fx_px: 570.3                  # px, range [1, 100000], focal length
  fy_px: 570.3                  # px, range [1, 100000], focal length
  cx_px: 319.5                  # px, range [0, 640] (0 to width_px), principal point
  cy_px: 239.5                  # px, range [0, 480] (0 to height_px)
  distortion_model: plumb_bob   # plumb_bob | none
  distortion: [0, 0, 0, 0, 0]   # unitless, range [-10, 10], k1 k2 p1 p2 k3, 0..5 entries
rate_hz: 30                     # Hz, range [0.1, 1000], frame rate
min_range_m: 0.5                # m, range [0, 100], nearer surfaces give no depth
max_range_m: 3.5                # m, range [0, 100], farther surfaces give no depth
