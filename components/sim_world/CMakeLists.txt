# hpt::sim_world: the simulated world (a virtual operator moving the TOB or its driver tip along a
# scripted path with a speed profile and hand jitter; ground truth at any simulated time). No DDS.
hpt_add_library(NAME sim_world
  SOURCES src/sim_world.cc
  PUBLIC_DEPS hpt::core)
# Its DDS shell (hpt/sim/truth out, hpt/robot/state in), for the live demo.
hpt_add_component(NAME sim_world_component
  SOURCES src/sim_world_component.cc
  PUBLIC_DEPS hpt::sim_world)
