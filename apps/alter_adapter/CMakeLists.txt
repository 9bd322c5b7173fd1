# apps/alter_adapter: declared here.
