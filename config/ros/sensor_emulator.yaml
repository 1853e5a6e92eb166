# Sensor emulator node (nmpc_formation.ros.sensor_emulator_node).
sensor_emulator:
  ros__parameters:
    scenario: config/scenarios/paper.yaml
    timing: lockstep          # lockstep | realtime
    seed: -1                  # noise seed; -1 = the scenario's
    executor: events          # events: rclpy's EventsExecutor, truth read by hand with its MessageInfo (docs/ros.md, Executors); single: SingleThreadedExecutor
    report_path: ""           # final counts (JSON: what it refused, per input and reason), written at exit; "" for none
    publish_order: [""]       # followers in the order their sensors are written each step; [""] = the scenario's (the launcher deals them from its process groups: F1, F9, F2, ...)
