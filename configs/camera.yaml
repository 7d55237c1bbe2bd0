# RGB-D camera: Asus Xtion PRO LIVE at VGA (the paper's sensor).
# Every field is required; the value written here is the default.
name: xtion_pro_live            # text
intrinsics:
  width_px: 640                 # px, [16, 8192]
  height_px: 480                # px, [16, 8192]
  fx_px: 570.3                  # px, focal length
  fy_px: 570.3                  # px
  cx_px: 319.5                  # px, principal point
  cy_px: 239.5                  # px
  distortion_model: plumb_bob   # plumb_bob | none
  distortion: [0, 0, 0, 0, 0]   # k1 k2 p1 p2 k3 (unitless), 0..5 entries
rate_hz: 30                     # Hz, frame rate, [0.1, 1000]
min_range_m: 0.5                # m, nearer surfaces give no depth
max_range_m: 3.5                # m, farther surfaces give no depth
