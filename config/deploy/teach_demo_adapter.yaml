# The ALTER adapter of the teaching session (keys of hpt::puma_alter::AdapterLinkConfig). The
# tool X_F_T (x, y, z mm, yaw, pitch, roll deg) must equal the session's
# path_store.playback.tool_xyz_mm / tool_ypr_deg (config/deploy/teach_demo_session.yaml): set
# points are torch tip poses X_W_T.
device: /tmp/hpt_teach_demo.pty
realtime_priority: 30   # SCHED_FIFO link loop (normal priority, with a note, without CAP_SYS_NICE)
adapter:
  tool_f_t: [0.0, -80.0, 780.0, 0.0, 0.0, 180.0]
