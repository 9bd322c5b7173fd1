# hpt_puma_sim: the PUMA controller end of the ALTER link on a pseudo-terminal.
hpt_add_app(NAME puma_sim SOURCES main.cc DEPS hpt::puma_alter hpt::framework hpt::cli)
