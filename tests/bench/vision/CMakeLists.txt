# tests/bench/vision: declared here.
