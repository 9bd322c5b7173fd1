# tests/bench/framework: declared here.
