# tests/system/recorder: declared here.
