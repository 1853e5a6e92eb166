# The leader's see-and-avoid on J3Cubs under noise: failed_follower_leader_jsbsim.yaml (F1 fails abeam the Cub leader,
# which then turns into its path; the leader's filter on the Cub's envelope and lag, the others at a Cub's 9.84 m/s^2,
# 3 s backups), NMPCF-M, 1x and 2x noise, seeds 0-99, the leader blind or avoiding: 400 flights
# (docs/safety_filter.md, "The leader").
name: leader_guard_jsbsim
description: failed_follower_leader_jsbsim on J3Cubs; the leader blind / avoiding; noise 1x / 2x; nmpcf-m; seeds 0-99
scenario: ../scenarios/failed_follower_leader_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
variants:
  - {name: leader blind, set: {leader.safety_filter: false}}
  - {name: leader avoids, set: {leader.safety_filter: true}}
