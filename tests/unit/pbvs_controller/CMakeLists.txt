# tests/unit/pbvs_controller: declared here.
