# The live teaching session on two PCs, unicast discovery, plain DDS (no DDS Security: for
# comparison with teach.yaml, the secured default). From the repository root:
#   server PC (10.77.0.2): build/<dir>/bin/hpt_launch --host server config/two_pc/teach_plain.yaml
#   client PC (10.77.0.1): build/<dir>/bin/hpt_launch --host client config/two_pc/teach_plain.yaml
# Start the server PC's part first. The server PC runs the emulated PUMA 761 on a pseudo-terminal
# and the ALTER adapter (with a real controller: the adapter alone, --device its serial line); the
# client PC the simulated world and the client, which saves out/launch_demo/taught_path.* and
# plays the path back. The client PC's launch ends when the client does; the server PC's runs
# until Ctrl-C. Each HumanPT app gets --participant <its host's file>.
name: teach two PCs, plain
stop_grace_ms: 4000
hosts:
  - {name: client, participant: config/two_pc/client_plain.yaml}
  - {name: server, participant: config/two_pc/server_plain.yaml}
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
