# tests/system/framework: declared here.
