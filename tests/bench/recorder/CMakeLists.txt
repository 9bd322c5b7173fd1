# tests/bench/recorder: recording throughput against dd on the same disk, recording over DDS and
# replay timing (never a test).
hpt_add_benchmark(NAME recorder_bench SOURCES recorder_bench.cc replay_bench.cc bench_main.cc
  DEPS hpt::recorder hpt::recorder_dds hpt::host)
