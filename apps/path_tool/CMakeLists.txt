# apps/path_tool: declared here.
