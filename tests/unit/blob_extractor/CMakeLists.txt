# tests/unit/blob_extractor: declared here.
