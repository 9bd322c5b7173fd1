# The paper's experiments end to end in lockstep (every stage's algorithm on simulated time).
hpt_add_test(NAME teach_lockstep_system_test SOURCES teach_lockstep_test.cc DEPS hpt::lockstep
  LABELS system TIMEOUT 240)
