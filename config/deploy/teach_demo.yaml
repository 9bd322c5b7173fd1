# The live teaching session without the demo's report (run from the repository root):
#   build/<dir>/bin/hpt_launch config/deploy/teach_demo.yaml
# The emulated PUMA 761 on a pseudo-terminal, the ALTER adapter (server), the simulated world and
# the client, over DDS shared memory on domain 0. The client saves out/launch_demo/taught_path.*
# and plays the path back; the launch ends when the client does. hpt_demo runs the same processes
# on a private domain and pty, and writes the error tables, plots and latency table as well.
name: teach demo
stop_grace_ms: 4000
processes:
  - name: robot
    app: puma_sim
    args: [--link, /tmp/hpt_teach_demo.pty, --rt-priority, "30"]
  - name: server
    app: alter_adapter
    args: [--device, /tmp/hpt_teach_demo.pty, --config, config/deploy/teach_demo_adapter.yaml]
    start_delay_ms: 700
  - name: world
    app: world
    args: [--config, config/deploy/teach_demo_session.yaml]
  - name: client
    app: client
    args: [--config, config/deploy/teach_demo_session.yaml, --out, out/launch_demo]
    wait: true
