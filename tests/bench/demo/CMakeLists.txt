# tests/bench/demo: declared here.
