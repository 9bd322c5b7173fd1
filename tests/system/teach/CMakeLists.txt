# tests/system/teach: declared here.
