# components/blob_extractor: targets are declared here with hpt_add_library / hpt_add_component.
