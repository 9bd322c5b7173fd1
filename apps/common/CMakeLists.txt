# hpt::cli: what every app's command line shares (exit code 2 on a bad command line, validators
# for options that take a duration or a period).
hpt_add_library(NAME cli SOURCES src/command_line.cc PUBLIC_DEPS CLI11::CLI11)
