# tests/bench/teach: declared here.
