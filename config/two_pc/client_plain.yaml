# Plain (no DDS Security; for comparison, config/two_pc/client.yaml is the secured file): the
# client PC (vision: hpt_world, hpt_client) at 10.77.0.1, the server PC (robot) at 10.77.0.2.
# Unicast discovery: to this PC's own address (its processes find each other) and to the other
# PC's. Between the PCs the data goes over UDP; inside a PC over shared memory.
domain_id: 0
name: hpt_client
transport: lan
lan:
  interfaces: [10.77.0.1]
  peers: [10.77.0.1, 10.77.0.2]
