# Two PCs (client: vision; server: robot). Replace the addresses with your hosts'.
# Unicast discovery to the listed peers; nothing is sent to any other address.
domain_id: 0
name: hpt_client
transport: lan
lan:
  interfaces: [10.77.0.1]
  peers: [10.77.0.2]
  discovery_server: ""
