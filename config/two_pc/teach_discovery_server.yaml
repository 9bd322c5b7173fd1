# The live teaching session on two PCs through a Fast DDS discovery server on the server PC
# (fastdds-tools' `fastdds discovery -i 0 -l 10.77.0.2 -p 11811`), for cells with more PCs: every
# participant is a client of the server and needs no list of peers. Run from the repository root:
#   server PC (10.77.0.2): build/<dir>/bin/hpt_launch --host server config/two_pc/teach_discovery_server.yaml
#   client PC (10.77.0.1): build/<dir>/bin/hpt_launch --host client config/two_pc/teach_discovery_server.yaml
# Otherwise as config/two_pc/teach.yaml.
name: teach two PCs, discovery server
stop_grace_ms: 4000
hosts:
  - {name: client, participant: config/two_pc/client_discovery_server.yaml}
  - {name: server, participant: config/two_pc/server_discovery_server.yaml}
processes:
  - name: discovery
    host: server
    command: fastdds
    args: [discovery, -i, "0", -l, 10.77.0.2, -p, "11811"]
  - name: robot
    host: server
    app: puma_sim
    args: [--link, /tmp/hpt_teach_two_pc.pty, --rt-priority, "30"]
    start_delay_ms: 500
  - name: server
    host: server
    app: alter_adapter
    args: [--device, /tmp/hpt_teach_two_pc.pty, --config, config/deploy/teach_demo_adapter.yaml]
    start_delay_ms: 700
  - name: world
    host: client
    app: world
    args: [--config, config/deploy/teach_demo_session.yaml]
  - name: client
    host: client
    app: client
    args: [--config, config/deploy/teach_demo_session.yaml, --out, out/launch_demo]
    wait: true
