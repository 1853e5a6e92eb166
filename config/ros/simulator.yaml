# Simulator node (nmpc_formation.ros.simulator_node); scripts/run_formation.sh adds scenario, timing, report_path.
simulator:
  ros__parameters:
    scenario: config/scenarios/paper.yaml
    timing: lockstep          # lockstep | realtime
    command_hold_s: 0.5       # a vehicle whose commands stop keeps its last one this long [s sim], then flies straight
    command_timeout_s: 5.0    # lockstep: wall wait for a missing command before holding the last one [s] (> a follower's sensor_grace_s + intent_grace_s)
    silent_wait_s: 0.5        # lockstep: wall wait per step for a silent vehicle that still sends commands (late ones) within command_timeout_s [s]; a dead one is not waited for
    ready_timeout_s: 30.0     # wall wait for every node to report ready [s]
    settle_s: 0.3             # wall pause between all-ready and step 0 [s]; an observer that must see step 0
                              # is in the wait set instead (ros.ready_beacon; the launcher's monitor always is)
    realtime_factor: 1.0      # realtime: simulated s per wall s
    lockstep_pace: 0.0        # lockstep: at most this many simulated s per wall s (a step never before dt / pace after the last); 0 = as fast as every command arrives
    deadline_s: 0.0           # a command later than this [s wall] after its step's truth was published is late; 0 = dt / realtime_factor
    executor: events          # events: rclpy's EventsExecutor (a callback ~50 us of CPU, not 200-300 us); single: SingleThreadedExecutor
    report_path: ""           # final states and applied commands (.npz); "" for none
    wait_for: [""]            # [""]: /leader, /sensor_emulator and /<F>/follower for every follower
