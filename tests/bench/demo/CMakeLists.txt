# Live demo latency (capture -> CORRECTION, cycle time): runs hpt_demo.
hpt_add_benchmark(NAME demo_latency_bench SOURCES demo_latency_bench.cc DEPS hpt::testing hpt::core)
if(TARGET demo_latency_bench)
  add_dependencies(demo_latency_bench hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter)
endif()
