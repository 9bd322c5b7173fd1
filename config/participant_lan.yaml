# Two PCs (client: vision; server: robot). Replace the addresses with your hosts'.
# Unicast discovery to the listed peers; nothing is sent to any other address. Each PC lists its
# own address among the peers as well as the other PC's: discovery is unicast only, so the
# processes of one PC find each other through it (their data then goes over shared memory).
# config/two_pc/ holds a ready pair for the client PC 10.77.0.1 and the server PC 10.77.0.2.
domain_id: 0
name: hpt_client
transport: lan
lan:
  interfaces: [10.77.0.1]
  peers: [10.77.0.1, 10.77.0.2]
  discovery_server: ""
