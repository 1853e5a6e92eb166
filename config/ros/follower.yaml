# Follower nodes (nmpc_formation.ros.follower_node), one process each in namespace /<name>: /F1/follower, ...
/**/follower:
  ros__parameters:
    scenario: config/scenarios/paper.yaml
    timing: lockstep          # lockstep | realtime
    name: ""                  # the vehicle; "" = the last part of the namespace (-r __ns:=/F1)
    slot: ""                  # whose formation slots to fly; "" = name
    mode: auto                # auto | nmpcf | nmpcf-m | nmpcf-zero
    communication: true       # false: no radio (subscribe to no intent, send none)
    comm_failure_at_s: -1.0   # radio failure time [s]: -1 the scenario's, .inf never
    intent_timeout_s: 0.35    # realtime: an intent older than this [s sim] is stale -> link lost
    intent_grace_s: 1.0       # lockstep: wall wait for an expected intent before the link is lost [s]
    publish_plan: false       # true: its plan on /<name>/plan every step, radio or not (the live view; --viz sets it)
    sensor_grace_s: 1.0       # lockstep: wall wait for a step's valid sensors before it is flown as a dropout [s]
    diagnostics_period_s: 1.0 # simulated time between /diagnostics statuses [s]; a change of level, message or mode at once; 0 = every step
    executor: events          # events: rclpy's EventsExecutor, /clock read by hand with its MessageInfo (docs/ros.md, Executors); single: SingleThreadedExecutor
    trigger: arrival          # realtime: solve when the sensors of a step are in (arrival) or on a wall timer at dt (timer)
    report_path: ""           # final JSON summary; "" for none
    max_range_m: 10000.0      # a range measurement beyond this [m] is refused (that row only); >= the scenario's sensors.max_range_m
    max_speed_mps: 200.0      # an own speed |V| beyond this [m/s] is refused
