# tests/unit/recorder: declared here.
