# The leader's see-and-avoid (leader.safety_filter, core/leader_guard.py, docs/safety_filter.md "The leader"):
# safety.yaml at 100 seeds had a failed F1 drift into the leader at 4.8 m (failed_follower, 3x noise, seed 68), and
# nothing in the formation protects the leader. Here the failed follower and the paper's scenario (the cost: false
# alarms against followers that are not in danger) with the followers' filter on as safety.yaml's 'filter on', the
# leader blind (those very flights) or avoiding, with every vehicle at 2 g or with teammates at 1 g watched
# (controller.safety_teammate_accel_max_mps2: 9.81, for the followers' filters and the leader's alike); noise 1x, 2x,
# 3x; NMPCF-M, point mass. 2 scenarios x 3 variants x 3 noise levels x 100 seeds = 1800 flights.
name: leader_guard
description: failed_follower and paper; the leader blind / avoiding (2 g) / avoiding (teammates 1 g); noise 1x-3x
scenario: [../scenarios/failed_follower.yaml, ../scenarios/paper.yaml]
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
  - {name: 3x, range_noise_m: 3.0, los_noise_deg: 1.5, dropout_probability: 0.3, rates: estimated}
variants:
  - {name: leader blind, set: {controller.safety_filter: true}}
  - {name: leader avoids, set: {controller.safety_filter: true, leader.safety_filter: true}}
  - {name: leader avoids teammates 1 g, set: {controller.safety_filter: true, leader.safety_filter: true,
                                              controller.safety_teammate_accel_max_mps2: 9.81}}
