# tests/unit/calibration: declared here.
