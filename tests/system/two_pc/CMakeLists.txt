# The teaching session split over two "PCs": hpt_demo --two-pc puts the client PC and the server
# PC in two network namespaces joined by a veth pair (10.77.0.1, 10.77.0.2) and runs each part
# with hpt_launch --host. Root and `ip netns` are needed; without them the tests say so and skip.
# REALTIME: they run in real time.
hpt_add_test(NAME two_pc_system_test
  SOURCES two_pc_system_test.cc
  LABELS system
  TIMEOUT 300
  REALTIME)
add_dependencies(two_pc_system_test hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter hpt_launch)
# The server PC's clock hours ahead (a time namespace): the client maps the stamps, and without
# the mapping the session fails; without a clock server the client refuses to run (no root).
hpt_add_test(NAME two_pc_time_test SOURCES two_pc_time_test.cc LABELS system TIMEOUT 420 REALTIME)
add_dependencies(two_pc_time_test hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter hpt_launch)

# The lan profile on 127.0.0.1: shared memory inside a host, UDP unicast discovery (no root).
hpt_add_test(NAME lan_profile_test SOURCES lan_profile_test.cc DEPS hpt::framework LABELS system TIMEOUT 60)

# The split session through a faulty wire: hpt_demo --two-pc --link-fault joins the PCs through
# hpt_link_fault in a third namespace; 5 % loss each way and 2 ms each way still teach to the
# targets with >= 99 % of the screws in their own ALTER cycle. Root and `ip netns` needed
# (skipped otherwise). REALTIME: they run in real time.
hpt_add_test(NAME link_faults_test
  SOURCES link_faults_test.cc
  LABELS system
  TIMEOUT 300
  REALTIME)
add_dependencies(link_faults_test hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter hpt_launch hpt_link_fault)

# DDS Security on two PCs (root and `ip netns`, else they skip): the secured split session, and
# intruders in a third namespace (a plain participant, another CA, a stolen viewer identity)
# that publish screws at the adapter; the link carries only 10.77.0.0/24. intruder_main.cc is
# the intruders' (and the control's) participant. REALTIME: the emulator and the session run in
# real time.
add_executable(hpt_two_pc_intruder intruder_main.cc)
target_link_libraries(hpt_two_pc_intruder PRIVATE hpt::framework hpt::warnings hpt_link_options)
set_target_properties(hpt_two_pc_intruder PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests"
  CXX_EXTENSIONS OFF)
hpt_add_test(NAME two_pc_security_test
  SOURCES two_pc_security_test.cc
  DEPS hpt::framework
  LABELS system
  TIMEOUT 300
  REALTIME)
add_dependencies(two_pc_security_test hpt_two_pc_intruder hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter
  hpt_launch)
target_compile_definitions(two_pc_security_test PRIVATE HPT_INTRUDER_PATH="$<TARGET_FILE:hpt_two_pc_intruder>")
