# apps/replay: declared here.
