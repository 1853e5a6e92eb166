# A failed follower in the leader's path: F1 flies abeam the leader, 70 m to its left, fails at 3 s (straight on from
# then) and the leader turns left into its path at 4 s (a_N 3 m/s^2, a 300 m radius), as its profile says. Nothing in
# the formation protects the leader: F1 solves nothing any more and the leader flies its profile. With
# leader.safety_filter the leader sees F1 with the followers' passive sensor and its filter keeps R_c
# (core/leader_guard.py, docs/safety_filter.md "The leader"; test/unit/test_leader_guard.py).
name: failed_follower_leader
description: F1 fails abeam the leader, which turns into its path at 4 s; the leader sees and avoids
duration_s: 30.0
seed: 0
leader:
  name: leader
  initial: [30.0, 0.0, 0.0, 0.0]       # [Vx (m/s), Vy (m/s), X (m), Y (m)]
  acceleration:
    tangential: {type: constant, value: 0.0}
    normal:     {type: piecewise_constant, times_s: [0.0, 4.0], values: [0.0, 3.0]}
  safety_filter: true                  # the leader sees and avoids (core/leader_guard.py)
followers:
  F1: {initial: [30.0, 0.0, 0.0, 70.0], fails_at_s: 3.0}   # flies on straight from 3 s, solves and sends nothing
missions:
  - {name: I, start_s: 0.0, end_s: 30.0, slots: {F1: {rho_d_m: 70.0, theta_d_deg: 90.0}}}
controller:
  dt_s: 0.1
  horizon_steps: 50
  u_max_g: 2.0
  p0_diag: [1.0, 5000.0]
  collision_radius_m: 30.0
  mu: 10000.0
  tolerance: 1.0e-7
  max_iterations: 200
  method: lbfgs
  safety_filter: true
sensors:
  range_noise_m: 0.0
  los_noise_deg: 0.0
  dropout_probability: 0.0
  rates: measured
communication:
  failure_at_s: null
