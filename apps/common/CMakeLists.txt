# hpt::cli: every app's command line, a facade over CLI11 compiled once here (an app's main then
# compiles no CLI11 code: about 9 s of CPU less per main), with the conventions the apps share
# (exit code 2 on a bad command line, validators for durations, periods and rates).
hpt_add_library(NAME cli SOURCES src/command_line.cc PRIVATE_DEPS CLI11::CLI11)
