# tests/component/recorder: declared here.
