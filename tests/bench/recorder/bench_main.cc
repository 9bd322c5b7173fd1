// The recorder benchmarks' main (recorder_bench.cc, replay_bench.cc).
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
