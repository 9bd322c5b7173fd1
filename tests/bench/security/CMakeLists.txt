hpt_add_benchmark(NAME hpt_secure_round_trip_bench SOURCES secure_round_trip_bench.cc DEPS hpt::framework)
