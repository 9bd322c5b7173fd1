# hpt_vision_offline: the vision chain on an image folder or video with a calibration file.
hpt_add_app(NAME vision_offline
  SOURCES main.cc
  DEPS hpt::blob_extractor hpt::triangulator hpt::tob_tracker hpt::psvs_grabber hpt::vision_models hpt::cli)
