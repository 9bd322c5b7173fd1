# The console's Foxglove protocol pieces (no sockets): server messages, client operations and
# their refusals, binary frames; the server's options (session token, allowed origins).
hpt_add_test(NAME console_unit_test SOURCES foxglove_test.cc DEPS hpt::console_lib LABELS unit)
