# The console's cost to the chain (capture -> CORRECTION with 0, 1, 3 browsers; image stream;
# console CPU): runs console_cost.mjs, which runs hpt_demo and hpt_console.
hpt_add_benchmark(NAME console_cost_bench SOURCES console_cost_bench.cc DEPS hpt::testing hpt::core)
if(TARGET console_cost_bench)
  add_dependencies(console_cost_bench hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter hpt_console)
endif()
