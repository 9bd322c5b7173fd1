# Two processes over shared memory: a synthetic complex-image source and a frame checker.
name: frame check
processes:
  - name: checker
    app: frame_check
    args: [--role, check, --frames, "360", --rate, "36"]
    wait: true
  - name: source
    app: frame_check
    args: [--role, source, --frames, "360", --rate, "36"]
