# tests/unit/sim_world: declared here.
