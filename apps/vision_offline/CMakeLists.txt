# apps/vision_offline: declared here.
