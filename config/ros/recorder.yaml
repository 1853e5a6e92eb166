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
