# apps/mcap_tool: declared here.
