# tests/system/robot: declared here.
