# tests/unit/lockstep: the lockstep harness on recordings (hpt::lockstep RunOnRecording), bad input.
hpt_add_test(NAME lockstep_recording_test SOURCES recording_test.cc
  DEPS hpt::lockstep hpt::recorder hpt::recorder_testing LABELS unit)
