# hpt::tob_tracker: the algorithm layer (identification, eqs. (7)-(9), flange-pose interpolation,
# tilted-disc bias correction, uncertainty). The DDS shell comes with the framework.
hpt_add_library(NAME tob_tracker
  SOURCES src/tob_tracker.cc
  PUBLIC_DEPS hpt::core hpt::vision_models)
# Its DDS shell.
hpt_add_component(NAME tob_tracker_component
  SOURCES src/tob_tracker_component.cc
  PUBLIC_DEPS hpt::tob_tracker hpt::triangulator hpt::triangulator_component)
