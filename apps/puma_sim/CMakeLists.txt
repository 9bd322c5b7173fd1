# apps/puma_sim: declared here.
