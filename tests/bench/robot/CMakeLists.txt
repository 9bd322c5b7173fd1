# tests/bench/robot: declared here.
