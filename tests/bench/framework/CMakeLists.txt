hpt_add_benchmark(NAME hpt_latency_bench SOURCES latency_bench.cc DEPS hpt::framework)
