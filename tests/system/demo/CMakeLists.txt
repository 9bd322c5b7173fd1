# System tests of the live demo: the robot emulator on a pty, the ALTER adapter, the world and
# the client as processes over DDS shared memory. REALTIME: they run in real time.
hpt_add_test(NAME demo_system_test
  SOURCES demo_system_test.cc
  DEPS hpt::path_store hpt::seam hpt::sim_world hpt::framework
  LABELS system
  TIMEOUT 600
  REALTIME)
add_dependencies(demo_system_test hpt_path_tool hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter hpt_launch)
