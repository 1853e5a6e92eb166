# Live view node (src/nmpc_formation/ros/viz_node.py); see docs/live_view.md. Started by run_formation.sh --viz.
viz:
  ros__parameters:
    scenario: config/scenarios/paper.yaml
    rate_hz: 5.0                # scene publications per wall second (lockstep flies ~60 steps/s: the newest is shown)
    trail_every: 5              # one pose of a vehicle's nav_msgs/Path every 5 steps (0.5 s at dt 0.1 s)
    collision_radius_m: -1.0    # radius of the R_c circles [m]; -1: the scenario's controller.collision_radius_m
    tf: true                    # publish /tf world -> <v>/base_link when tf2_msgs is installed
    foxglove: false             # true: also serve the scene on ws://foxglove_host:foxglove_port (run_formation --foxglove)
    foxglove_host: 127.0.0.1    # 0.0.0.0 to let another machine's Foxglove connect
    foxglove_port: 8765         # Foxglove's default; 0: any free port (the node logs it and says it on /diagnostics)
