# Leader node (nmpc_formation.ros.leader_node).
leader:
  ros__parameters:
    scenario: config/scenarios/paper.yaml
    timing: lockstep          # lockstep | realtime
    intent_enabled: true      # false: --no-intent; switch at runtime with std_srvs/SetBool on /leader/set_intent_enabled
    comm_failure_at_s: -1.0   # radio failure time [s]: -1 the scenario's, .inf never
    report_path: ""           # final counts (JSON: what it refused, per input and reason), written at exit; "" for none
    slot_min_interval_s: 10.0  # formation changes at least this far apart [s, simulated] (issue 25; 0: no limit)
    sensor_grace_s: 1.0       # leader.safety_filter, lockstep: wall wait for a step's sensors before it is flown as a dropout [s]
