hpt_add_app(NAME launch SOURCES main.cc launcher.cc DEPS hpt::core hpt::cli)
