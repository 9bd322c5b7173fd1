# The console's Foxglove protocol pieces (no sockets): server messages, client operations and
# their refusals, binary frames; the server's options (session token, allowed origins).
# The blob annotations: A, B, C and left/right from the TOB pose, the scan-line fallback, D.
# The taught-path scene: a line per segment, the 2-sigma ellipsoids, the breaks labelled.
hpt_add_test(NAME console_unit_test SOURCES foxglove_test.cc annotations_test.cc path_scene_test.cc DEPS hpt::console_lib LABELS unit)
