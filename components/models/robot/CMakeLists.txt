# hpt::robot_models: declared here.
