# tests/unit/models_vision: declared here.
