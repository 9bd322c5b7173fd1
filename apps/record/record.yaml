# hpt_record --config apps/record/record.yaml   (DdsRecorderConfig; every key is optional)
recorder:
  output_path: session.mcap        # with rotation: session_000.mcap, session_001.mcap, ...
  compression: zstd                # none, lz4, zstd
  compression_level: 1             # zstd -7..19, lz4 0..12
  chunk_size_bytes: 4194304        # what a crash can lose at most
  fsync: on_close                  # none, every_chunk, on_close
  queue_capacity_bytes: 268435456  # bounded queue between DDS threads and the writer
  queue_capacity_messages: 16384
  rotate_bytes: 0                  # 0 = never
  rotate_duration_s: 0             # 0 = never
allow: ["hpt/*"]                   # fnmatch patterns of topics to record
deny: []                           # e.g. ["hpt/vision/complex_image_sxga"]
topics: []                         # topics.h names to subscribe to without waiting for discovery
discover: true
start_immediately: true            # false: wait for kRecorderStart on hpt/tools/recorder_command
topic_suffix: ""
