# The two-PC cell on this machine (root): the cross-host hops robot state -> client and screw ->
# adapter over a veth pair, plain and secured, against shared memory; and capture -> CORRECTION of
# the split teaching loop, plain and secured. Prints tables; runs hpt_launch and the session's apps.
hpt_add_benchmark(NAME hpt_two_pc_bench SOURCES two_pc_bench.cc DEPS hpt::framework)
if(TARGET hpt_two_pc_bench)
  add_dependencies(hpt_two_pc_bench hpt_launch hpt_client hpt_world hpt_puma_sim hpt_alter_adapter)
endif()
