# tests/component/robot: declared here.
