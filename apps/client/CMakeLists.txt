# apps/client: declared here.
