# Recorder node (src/nmpc_formation/bag/recorder_node.py); see docs/bags.md.
recorder:
  ros__parameters:
    path: ""                 # the new bag's folder; set it: -p path:=runs/NAME
    storage: mcap            # mcap | sqlite3
    topics: [""]             # [""] or empty: every topic (discovered while recording); else these only
    exclude: [""]            # topics left out when recording every topic ([""]: none)
    overwrite: false         # true: replace an existing bag at path
    depth: 1000              # KEEP_LAST depth of each subscription (no loss at realtime with 8 followers)
    timestamp: receive       # bag time of a message: receive (middleware reception) | publish (source time)
    discovery_period_s: 0.1  # how often new topics are looked for [s]
    announce_ready: false    # true: its /diagnostics status says ready=true once subscribed (simulator wait_for)
    compression: none        # none | zstd (MCAP chunks; refused with sqlite3)
    flush_period_s: 0.5      # wall s between flushes: the most a SIGKILL loses (0: only at split and close)
    max_bag_duration_s: 0.0  # new data file <bag>_<i>.<ext> after this much bag time [s] (0: never)
    max_bag_size_mib: 0.0    # new data file after this many MiB (0: never)
