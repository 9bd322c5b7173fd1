# hpt::puma_alter: the robot link. DDCMP codec and link state machine, the ALTER profile codec,
# the serial transport, the controller emulator core (apps/puma_sim, tests) and the ALTER adapter
# algorithm with its link driver (apps/alter_adapter). No DDS here: the DDS shell is separate.
hpt_add_library(NAME puma_alter
  SOURCES src/ddcmp.cc src/ddcmp_link.cc src/alter.cc src/alter_profile.cc src/serial_port.cc
          src/alter_controller.cc src/emulator.cc src/alter_adapter.cc src/adapter_link.cc src/realtime.cc
  PUBLIC_DEPS hpt::core hpt::robot_models Threads::Threads)
