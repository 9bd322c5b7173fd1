# apps/frame_check: declared here.
