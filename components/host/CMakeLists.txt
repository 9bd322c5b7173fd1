# hpt::host: diagnostics and tuning of the machine the processes run on (what it runs that stalls
# real-time threads; CPUs kept awake around announced moments). Not part of hpt::core, which
# holds the process's own scheduling; the apps and the benches that measure timing link it.
hpt_add_library(NAME host SOURCES src/host_timing.cc PUBLIC_DEPS hpt::core Threads::Threads)
