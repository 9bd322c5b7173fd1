# tests/unit/puma_alter: declared here.
