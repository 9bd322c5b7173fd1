# Unit tests of hpt::puma_alter: DDCMP codec and link, ALTER codec, serial transport, the
# controller core, the adapter algorithm and the emulator's timing and line options.
hpt_add_test(NAME puma_alter_test
  SOURCES ddcmp_test.cc ddcmp_link_test.cc alter_test.cc serial_port_test.cc alter_controller_test.cc
          alter_adapter_test.cc config_test.cc emulator_test.cc
  DEPS hpt::puma_alter
  LABELS unit)

# The command checks through the adapter's DDS shell over real shared memory, with the emulated
# controller on a pseudo-terminal. REALTIME: the emulator paces the line in real time.
hpt_add_test(NAME puma_alter_dds_test
  SOURCES alter_dds_shell_test.cc
  DEPS hpt::puma_alter_dds
  LABELS unit
  TIMEOUT 60
  REALTIME)
