# Vision chain benchmarks: renderer per frame, triangulator + tracker, image -> TOB state.
hpt_add_benchmark(NAME vision_bench
  SOURCES vision_bench.cc
  DEPS hpt::psvs_grabber hpt::blob_extractor hpt::triangulator hpt::tob_tracker)
