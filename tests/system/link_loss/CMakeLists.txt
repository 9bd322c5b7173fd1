# System tests of a lost robot link in the live session: the emulator on a pty, the ALTER
# adapter, the world and the client as processes over DDS shared memory; the adapter is stopped
# (SIGSTOP/SIGCONT) or killed mid-teach. REALTIME: they run in real time.
hpt_add_test(NAME link_loss_system_test
  SOURCES link_loss_system_test.cc
  DEPS hpt::path_store hpt::framework
  LABELS system
  TIMEOUT 300
  REALTIME)
add_dependencies(link_loss_system_test hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter)
