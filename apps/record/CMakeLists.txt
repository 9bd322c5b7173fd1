# apps/record: declared here.
