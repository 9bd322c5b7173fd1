# hpt_mcap_tool: info, cat, check and recover for MCAP recordings (no DDS).
hpt_add_app(NAME mcap_tool SOURCES main.cc DEPS hpt::recorder hpt::cli)
