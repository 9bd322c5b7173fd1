# tests/bench/recorder: recording throughput against dd on the same disk (never a test).
hpt_add_benchmark(NAME recorder_bench SOURCES recorder_bench.cc DEPS hpt::recorder)
