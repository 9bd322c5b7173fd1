hpt_add_test(NAME seam_unit_test SOURCES seam_test.cc DEPS hpt::seam LABELS unit)
hpt_add_test(NAME seam_smooth_unit_test SOURCES smooth_test.cc DEPS hpt::seam hpt::sim_world LABELS unit)
hpt_add_test(NAME seam_weld_job_unit_test SOURCES weld_job_test.cc DEPS hpt::seam LABELS unit)
hpt_add_test(NAME seam_weld_job_file_unit_test SOURCES weld_job_file_test.cc DEPS hpt::seam LABELS unit)
hpt_add_test(NAME seam_weld_job_playback_test SOURCES weld_job_playback_test.cc
  DEPS hpt::seam hpt::sim_world hpt::path_store hpt::puma_alter LABELS unit)
