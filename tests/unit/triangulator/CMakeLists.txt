# tests/unit/triangulator: declared here.
