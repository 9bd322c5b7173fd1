# apps/demo: declared here.
