# The link fault injector (hpt_link_fault): a userspace wire between two interfaces with delay,
# jitter, loss, duplication, reordering, a bandwidth cap and scripted outages, for the two-PC tests
# on one machine (network namespaces and veth pairs; the kernel here has no netem).
# hpt::link_fault_model holds the fault model (pure, clock-free) and the AF_PACKET forwarder.
hpt_add_library(NAME link_fault_model SOURCES src/fault_model.cc src/forwarder.cc PUBLIC_DEPS hpt::core)
# The forwarder's Impl holds types of its own anonymous namespace, which GCC flags
# (-Wsubobject-linkage) once the file is included into a unity unit: it compiles alone.
set_source_files_properties(src/forwarder.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
hpt_add_app(NAME link_fault SOURCES link_fault_main.cc DEPS hpt::link_fault_model hpt::cli)

# The fault model on made-up arrival times: no sockets, no clock.
hpt_add_test(NAME link_fault_model_test SOURCES fault_model_test.cc DEPS hpt::link_fault_model LABELS unit TIMEOUT 60)

# The forwarder in a wire namespace between two host namespaces (root and `ip netns` needed;
# skipped otherwise), UDP on 10.77.0.0/24 only; and its command line.
hpt_add_test(NAME link_fault_system_test SOURCES link_fault_system_test.cc DEPS hpt::link_fault_model
  LABELS system TIMEOUT 180)
add_dependencies(link_fault_system_test hpt_link_fault)
