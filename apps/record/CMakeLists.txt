# hpt_record: records HumanPT DDS topics into MCAP (hpt::recorder_dds).
hpt_add_app(NAME record SOURCES main.cc DEPS hpt::recorder_dds hpt::cli)
