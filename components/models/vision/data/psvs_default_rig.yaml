%YAML:1.0
---
# HumanPT PSVS calibration: the project's default rig (the synthetic twin's camera, identical to
# tests/data/psvs_frames/rig.json). OpenCV FileStorage YAML, read by
# hpt::models::LoadPsvsCalibration. Every key is required except m_mm and l_mm.
# Pixels: pixel (0,0) is centred at (0,0). Lengths: mm.
image_width_px: 640        # complex image width, px
image_height_px: 480       # complex image height, px
a_u_px: 1000.              # real camera scale factor along u, px (eq. 1)
a_v_px: 1000.              # real camera scale factor along v, px
skew_px: 0.                # skew c, px
u0_px: 319.5               # real camera image centre (also the distortion centre), px
v0_px: 239.5
k1: -0.12                  # OpenCV distortion k1, k2, p1, p2, k3 (normalised coordinates)
k2: 0.05
p1: 5.0000000000000001e-04
p2: -2.9999999999999997e-04
k3: 0.
baseline_mm: 100.          # PSVS baseline b, mm (eq. 3)
u0_right_px: 319.5         # right virtual view image centre, px
v0_right_px: 239.5
u0_left_px: 319.5          # left virtual view image centre, px
v0_left_px: 239.5
mirror_thickness_mm: 1.    # beam splitter thickness d, mm (eqs. 5-6)
n_glass: 1.5               # refraction index of the glass
n_air: 1.                  # refraction index of air
mirror_angle_deg: 45.      # angle between optical axis and beam splitter, deg
undistortion: 1            # the "Undistortion" switch (0/1)
refraction: 1              # the "Refraction" switch (0/1): 0 sets m = l = 0
