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
  path: trapezium                 # b1 = 451, b2 = 361, h = 45 mm (section 6)
  speed_mm_s: 25.0
  accel_mm_s2: 60.0
  hold_start_s: 1.5
  hold_end_s: 1.0
session:
  playback: true
