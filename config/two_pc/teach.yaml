# The live teaching session on two PCs, unicast discovery, DDS Security on (each PC's keystore at
# /etc/hpt/keystore, see config/two_pc/client.yaml; teach_plain.yaml runs plain). From the
# repository root:
#   server PC (10.77.0.2): build/<dir>/bin/hpt_launch --host server config/two_pc/teach.yaml
#   client PC (10.77.0.1): build/<dir>/bin/hpt_launch --host client config/two_pc/teach.yaml
# Start the server PC's part first. The server PC runs the emulated PUMA 761 on a pseudo-terminal
# and the ALTER adapter (with a real controller: the adapter alone, --device its serial line); the
# client PC the simulated world and the client, which saves out/launch_demo/taught_path.* and
# plays the path back. The client PC's launch ends when the client does; the server PC's runs
# until Ctrl-C. Each HumanPT app gets --participant <its host's file>.
name: teach two PCs
stop_grace_ms: 4000
hosts:
  - {name: client, participant: config/two_pc/client.yaml}
  - {name: server, participant: config/two_pc/server.yaml}
processes:
  - name: robot
    host: server
    app: puma_sim
    args: [--link, /tmp/hpt_teach_two_pc.pty, --rt-priority, "30"]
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
