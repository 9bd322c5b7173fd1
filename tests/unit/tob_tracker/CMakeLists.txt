# tests/unit/tob_tracker: declared here.
