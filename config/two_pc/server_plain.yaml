# Plain (no DDS Security; for comparison, config/two_pc/server.yaml is the secured file): the
# server PC (robot: hpt_puma_sim or the real controller's line, hpt_alter_adapter) at
# 10.77.0.2, the client PC (vision) at 10.77.0.1. Unicast discovery: to this PC's own address and
# to the other PC's. Between the PCs the data goes over UDP; inside a PC over shared memory.
domain_id: 0
name: hpt_server
transport: lan
lan:
  interfaces: [10.77.0.2]
  peers: [10.77.0.2, 10.77.0.1]
