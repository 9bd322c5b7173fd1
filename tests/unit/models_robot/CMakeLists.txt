# tests/unit/models_robot: declared here.
