# hpt_alter_adapter: the server PC's ALTER adapter (serial link + DDS shell).
hpt_add_app(NAME alter_adapter SOURCES main.cc DEPS hpt::puma_alter_dds hpt::cli)
