# System tests of the robot link: the controller emulator and the ALTER adapter over a real
# pseudo-terminal, at the line rates of the profile. REALTIME: they pace bytes in real time; the
# thousand-cycle soak, whose bound is zero missed cycles, runs alone.
hpt_add_test(NAME robot_link_system_test
  SOURCES robot_link_system_test.cc
  DEPS hpt::puma_alter
  LABELS system
  TIMEOUT 90
  REALTIME
  ALONE "*ThousandCycles*")

# The adapter's DDS shell end to end: FlangeScrew in over shared memory, RobotState out, the
# emulated flange moving on the pseudo-terminal link.
hpt_add_test(NAME robot_dds_system_test
  SOURCES robot_dds_system_test.cc
  DEPS hpt::puma_alter_dds
  LABELS system
  TIMEOUT 60
  REALTIME)

# apps/puma_sim as its own process, driven by the adapter link over the device it links.
hpt_add_test(NAME puma_sim_process_test
  SOURCES puma_sim_process_test.cc
  DEPS hpt::puma_alter
  LABELS system
  TIMEOUT 60
  REALTIME)
add_dependencies(puma_sim_process_test hpt_puma_sim)

# An ALTER host written only from the reference profile (its own DDCMP framing, CRC and ALTER
# encoding, not the project's codec) drives the emulator over a real pseudo-terminal.
hpt_add_test(NAME reference_host_system_test
  SOURCES reference_host_system_test.cc
  DEPS hpt::puma_alter
  LABELS system
  TIMEOUT 60
  REALTIME)
