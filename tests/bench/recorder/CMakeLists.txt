# tests/bench/recorder: declared here.
