hpt_add_app(NAME frame_check SOURCES main.cc DEPS hpt::framework hpt::cli)
