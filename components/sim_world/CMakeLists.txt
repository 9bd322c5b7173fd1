# components/sim_world: declared here.
