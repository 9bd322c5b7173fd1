# Benchmarks of the robot side: the live link (cycle period, jitter, adapter processing over 2000
# cycles against the emulator on a pseudo-terminal) and the per-cycle algorithms.
hpt_add_benchmark(NAME robot_link_bench SOURCES robot_link_bench.cc DEPS hpt::puma_alter)
