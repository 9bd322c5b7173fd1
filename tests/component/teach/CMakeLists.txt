# tests/component/teach: declared here.
