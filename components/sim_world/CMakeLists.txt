# hpt::sim_world: the simulated world (a virtual operator moving the TOB or its driver tip along a
# scripted path with a speed profile and hand jitter; ground truth at any simulated time). No DDS.
hpt_add_library(NAME sim_world
  SOURCES src/sim_world.cc
  PUBLIC_DEPS hpt::core)
