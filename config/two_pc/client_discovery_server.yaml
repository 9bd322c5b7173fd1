# The client PC at 10.77.0.1 as a client of the Fast DDS discovery server on the server PC
# (`fastdds discovery -i 0 -l 10.77.0.2 -p 11811`, fastdds-tools; server id 0). Every participant
# announces itself to the server only; the data still goes straight between the participants.
# For larger cells: no list of peers to keep on every PC.
domain_id: 0
name: hpt_client
transport: lan
lan:
  interfaces: [10.77.0.1]
  discovery_server: 10.77.0.2:11811
