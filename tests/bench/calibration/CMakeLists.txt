# tests/bench/calibration: declared here.
