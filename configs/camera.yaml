# RGB-D camera: Asus Xtion PRO LIVE at VGA (the paper's sensor).
# Every field is required; the value written here is the default.
name: xtion_pro_live            # text; default xtion_pro_live
intrinsics:
  width_px: 640                 # px, [16, 8192]; default 640
  height_px: 480                # px, [16, 8192]; default 480
  fx_px: 570.3                  # px, focal length; default 570.3 (≈58° horizontal FOV)
  fy_px: 570.3                  # px; default 570.3
  cx_px: 319.5                  # px, principal point; default 319.5
  cy_px: 239.5                  # px; default 239.5
  distortion_model: plumb_bob   # plumb_bob | none; default plumb_bob
  distortion: [0, 0, 0, 0, 0]   # k1 k2 p1 p2 k3 (unitless), 0..5 entries; default all zero (rectified)
rate_hz: 30                     # Hz, frame rate, [0.1, 1000]; default 30
min_range_m: 0.5                # m, nearer surfaces give no depth; default 0.5
max_range_m: 3.5                # m, farther surfaces give no depth; default 3.5
