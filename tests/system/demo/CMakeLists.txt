# tests/system/demo: declared here.
