# Lockstep step time per cycle (image -> correction compute p50/p99) at 640x480.
hpt_add_benchmark(NAME teach_lockstep_bench SOURCES teach_bench.cc DEPS hpt::lockstep)
