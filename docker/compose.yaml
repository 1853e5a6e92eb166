# The nodes of scripts/run_formation.sh, one container each, on the paper's scenario (leader L,
# followers F1 and F2). Each runs the executable and the config/ros/<node>.yaml params file that
# the launcher (src/nmpc_formation/launch/commands.py) gives it; test/unit/test_packaging.py
# checks this. Commands and switches: docs/packaging.md. From the repository root:
#   mkdir -p out/bags && docker compose -f docker/compose.yaml build
#   docker compose -f docker/compose.yaml up --abort-on-container-exit --exit-code-from simulator
# Switches, as environment variables (defaults in brackets):
#   COMM_FAILURE_AT  radio failure time [s] of leader and followers (--comm-failure-at) [-1.0: the scenario's; .inf never]
#   INTENTS          false: no vehicle sends or uses intents (--no-intent) [true]
#   MODE             follower mode auto | nmpcf | nmpcf-m | nmpcf-zero (--mode) [auto]
#   TIMING           lockstep | realtime (--realtime) [lockstep]
#   SCENARIO         scenario file (--scenario) [config/scenarios/paper.yaml; others need their followers' services here]
#   BAG_DIR, BAG_NAME, BAG_OVERWRITE   the bag is BAG_DIR/BAG_NAME on the host [../out/bags, formation, false]
#   ROS_DOMAIN_ID    [101: outside the 1..100 that run_formation.sh reserves, so the two never meet]
#   ROS_AUTOMATIC_DISCOVERY_RANGE      [LOCALHOST, as run_formation.sh]
name: nmpc_formation

x-node: &node
  image: nmpc_formation:0.1.0
  build:
    context: ..
    dockerfile: docker/Dockerfile
  # DDS as between processes of one host: host network (discovery on localhost) and host IPC
  # (Fast DDS's shared-memory transport, which it picks for peers it sees on the same host).
  network_mode: host
  ipc: host
  init: true
  stop_signal: SIGINT  # what Ctrl-C and run_formation.sh send first; every node then shuts down cleanly
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-101}
    ROS_AUTOMATIC_DISCOVERY_RANGE: ${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
    PYTHONUNBUFFERED: "1"
    RCUTILS_LOGGING_BUFFERED_STREAM: "0"

services:
  recorder:
    <<: *node
    command: [nmpc-formation-recorder, --ros-args, --params-file, config/ros/recorder.yaml,
              -p, "path:=/bags/${BAG_NAME:-formation}", -p, "overwrite:=${BAG_OVERWRITE:-false}",
              -p, "announce_ready:=true"]  # as with --record: the simulator waits for it before step 0
    volumes:
      - ${BAG_DIR:-../out/bags}:/bags
    stop_grace_period: 30s  # drain and close the bag

  sensor_emulator:
    <<: *node
    command: [nmpc-formation-sensor-emulator, --ros-args, --params-file, config/ros/sensor_emulator.yaml,
              -p, "scenario:=${SCENARIO:-config/scenarios/paper.yaml}", -p, "timing:=${TIMING:-lockstep}"]

  leader:
    <<: *node
    command: [nmpc-formation-leader, --ros-args, --params-file, config/ros/leader.yaml,
              -p, "scenario:=${SCENARIO:-config/scenarios/paper.yaml}", -p, "timing:=${TIMING:-lockstep}",
              -p, "intent_enabled:=${INTENTS:-true}", -p, "comm_failure_at_s:=${COMM_FAILURE_AT:--1.0}"]

  follower_f1:
    <<: *node
    command: [nmpc-formation-follower, --ros-args, --params-file, config/ros/follower.yaml, -r, "__ns:=/F1",
              -p, "scenario:=${SCENARIO:-config/scenarios/paper.yaml}", -p, "timing:=${TIMING:-lockstep}",
              -p, "mode:=${MODE:-auto}", -p, "communication:=${INTENTS:-true}",
              -p, "comm_failure_at_s:=${COMM_FAILURE_AT:--1.0}"]

  follower_f2:
    <<: *node
    command: [nmpc-formation-follower, --ros-args, --params-file, config/ros/follower.yaml, -r, "__ns:=/F2",
              -p, "scenario:=${SCENARIO:-config/scenarios/paper.yaml}", -p, "timing:=${TIMING:-lockstep}",
              -p, "mode:=${MODE:-auto}", -p, "communication:=${INTENTS:-true}",
              -p, "comm_failure_at_s:=${COMM_FAILURE_AT:--1.0}"]

  # Started last, as by the launcher; it waits for leader, sensor_emulator, F1, F2 and the recorder
  # to be ready (the launcher's --record), flies the scenario and exits: --exit-code-from simulator
  # then stops the others.
  simulator:
    <<: *node
    command: [nmpc-formation-simulator, --ros-args, --params-file, config/ros/simulator.yaml,
              -p, "scenario:=${SCENARIO:-config/scenarios/paper.yaml}", -p, "timing:=${TIMING:-lockstep}",
              -p, "wait_for:=['/leader','/sensor_emulator','/F1/follower','/F2/follower','/recorder']"]
    depends_on: [recorder, sensor_emulator, leader, follower_f1, follower_f2]
