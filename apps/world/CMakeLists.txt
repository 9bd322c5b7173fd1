# apps/world: declared here.
