# hpt_replay: republishes an MCAP recording on its DDS topics (hpt::recorder_dds).
hpt_add_app(NAME replay SOURCES main.cc DEPS hpt::recorder_dds hpt::host hpt::cli)
