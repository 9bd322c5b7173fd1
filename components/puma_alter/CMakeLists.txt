# hpt::puma_alter: the robot link. DDCMP codec and link state machine, the ALTER profile codec,
# the serial transport, the controller emulator core (apps/puma_sim, tests) and the ALTER adapter
# algorithm with its link driver (apps/alter_adapter). No DDS here: the DDS shell is separate.
hpt_add_library(NAME puma_alter
  SOURCES src/ddcmp.cc src/ddcmp_link.cc src/alter.cc src/alter_profile.cc src/serial_port.cc
          src/alter_controller.cc src/emulator.cc src/alter_adapter.cc src/adapter_link.cc
  PUBLIC_DEPS hpt::core hpt::robot_models Threads::Threads)

# hpt::puma_alter_dds: the thin DDS shell of the adapter (RobotState out, FlangeScrew and
# PathSetPoint in), kept apart so that the link library and its tests need no DDS.
hpt_add_component(NAME puma_alter_dds
  SOURCES src/alter_dds_shell.cc
  PUBLIC_DEPS hpt::puma_alter)

# The byte codecs again, instrumented for libFuzzer and the sanitizers (fuzz preset only), so that
# tests/fuzz/fuzz_ddcmp gets coverage feedback from the decoder it attacks.
hpt_add_fuzzable(NAME puma_alter SOURCES src/ddcmp.cc src/ddcmp_link.cc src/alter.cc PUBLIC_DEPS hpt::core)
