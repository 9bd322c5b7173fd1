# tests/unit/psvs_grabber: declared here.
