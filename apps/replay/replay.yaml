# hpt_replay <file> --config apps/replay/replay.yaml   (DdsReplayerConfig; every key is optional)
player:
  rate: 1.0          # speed factor, (0, 1000]
  start_s: 0.0       # window start, s after the first message
  end_s: 0.0         # window end, s after the first message; 0 = to the end
  allow: []          # fnmatch patterns of topics to play (empty = all)
  deny: []
  loop: false
  step: false        # one message per line on stdin
topic_suffix: ""
wait_for_readers: 0  # readers each writer waits for before playing
wait_s: 2.0
