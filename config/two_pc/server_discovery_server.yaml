# The server PC at 10.77.0.2 as a client of the Fast DDS discovery server that runs on it
# (`fastdds discovery -i 0 -l 10.77.0.2 -p 11811`, fastdds-tools; server id 0).
domain_id: 0
name: hpt_server
transport: lan
lan:
  interfaces: [10.77.0.2]
  discovery_server: 10.77.0.2:11811
