# tests/unit/framework: declared here.
