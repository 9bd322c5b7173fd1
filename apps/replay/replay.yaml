# hpt_replay <file> --config apps/replay/replay.yaml   (DdsReplayerConfig; every key is optional)
player:
  rate: 1.0          # speed factor, (0, 1000]
  start_s: 0.0       # window start, s after the first message
  end_s: 0.0         # window end, s after the first message; 0 = to the end
  allow: []          # fnmatch patterns of topics to play (empty = all)
  deny: []
  loop: false
  step: false        # one message per line on stdin
  pacing: spin       # spin: sleep until spin_ms before each due time, then poll the clock; sleep: only sleep
  spin_ms: 0.5      # on a quiet 2-core machine 0.5 ms gave the subscribers p99 0.63 ms against 1.94 ms
                    # with 2 ms (whose spin takes a core from them); under load 2 ms did better (1.18 ms)
  timer_slack_ns: 1  # PR_SET_TIMERSLACK of the playing thread (0 = leave the default 50 us)
  realtime_priority: 50  # SCHED_FIFO priority of the playing thread (0 = normal); refused without CAP_SYS_NICE
  read_ahead_mib: 64 # read and decompress ahead on another thread (0 = in the playing thread)
  wake_ahead_ms: 2.0 # keep the CPUs awake (SCHED_IDLE pollers) from 2 ms before each due time to 1 ms after:
                     # a halted (v)CPU wakes the player and the subscribers up to ms late (0 = off)
topic_suffix: ""
wait_for_readers: 0  # readers each writer waits for before playing
wait_s: 2.0
