# tests/component/vision: declared here.
