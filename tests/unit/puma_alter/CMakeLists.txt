# Unit tests of hpt::puma_alter: DDCMP codec and link, ALTER codec, serial transport, the
# controller core, the adapter algorithm and the emulator's timing and line options.
hpt_add_test(NAME puma_alter_test
  SOURCES ddcmp_test.cc ddcmp_link_test.cc alter_test.cc serial_port_test.cc alter_controller_test.cc
          alter_adapter_test.cc config_test.cc emulator_test.cc
  DEPS hpt::puma_alter
  LABELS unit)
