# The live teaching session (hpt_demo, hpt_client, hpt_world): keys of hpt::client::SessionConfig
# (apps/client/session_config.h); absent keys keep their defaults. Lengths mm, angles deg.
twin:
  # Hand-eye X_F_C of the simulated rig: the PSVS beside the flange, looking along the flange's z.
  x_f_c_mm: [0.0, -80.0, 60.0]
  x_f_c_ypr_deg: [0.0, 0.0, 0.0]
pbvs:
  zcamera_offset_mm: 600.0        # the paper's desired point D on the camera axis
  stop_on_current_location: true
path_store:
  recorder:
    recording_delay_cycles: 10    # the paper's recording delay
    record_of: P                  # the driver tip traces the trapezium
    filter: robust_mean
  playback:
    # The torch tip T where the driver tip was while teaching: on the camera's axis (x_f_c_mm),
    # 60 + 600 + 120 mm out along the flange's z (camera, desired point D, driver X_G_P), its
    # frame turned half a turn about x (G faces the camera). The arm then retraces the flange
    # poses it has just reached while teaching; a shorter torch moves the flange toward the path
    # by the difference (with 250 mm the arm reaches its joint limits on the trapezium).
    tool_xyz_mm: [0.0, -80.0, 780.0]
    tool_ypr_deg: [0.0, 0.0, 180.0]
    speed_fraction: 0.5
operator:
  # The virtual operator: keys of hpt::sim_world::SimWorldConfig (components/sim_world). The
  # world places the script rigidly so that the TOB starts at the desired point D in front of the
  # camera (G facing the camera); the path keeps its relation to the TOB, so with the TOB yawed
  # 90 deg in the script the script's horizontal plane is square to the camera's axis and the
  # trapezium's bases run along the camera's y axis (sideways for the arm), its height along x.
  script: trapezium               # b1 = 451, b2 = 361, h = 45 mm (section 6), traced by the tip
  trapezium_start: base_midpoint  # from the middle of the long base round and back: 939 mm
  tob_ypr_deg: [90.0, 0.0, 0.0]
  stationary_duration_s: 29.68    # --path stationary: the paper's 106 vectors of 10 cycles
  start_dwell_s: 1.5
  end_dwell_s: 1.0
  speed:
    speed_mm_s: 25.0
    accel_mm_s2: 60.0
    vertex_dwell_s: 0.0           # the operator stops at each vertex and goes on at once
  jitter:                         # a steady hand, part of the truth
    position_sigma_mm: 0.05
    angle_sigma_deg: 0.02
    band_hz: 4.5
    seed: 7
session:
  playback: true
  loop_on_image: true            # the PBVS component steps on each image (step_on tob_state): one cycle to CORRECTION
