# hpt::vision_models: declared here.
