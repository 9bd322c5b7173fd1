# tests/unit/path_store: declared here.
