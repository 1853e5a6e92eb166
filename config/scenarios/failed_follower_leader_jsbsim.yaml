# failed_follower_leader.yaml on J3Cubs (JSBSim truth): F1 fails abeam the leader at 3 s and flies on straight; at 4 s
# the leader turns left into its path (3 m/s^2). The leader's filter flies the Cub's envelope and lag and the bound
# a team of Cubs needs (the others at a Cub's 9.84 m/s^2, 3 s backups: intruder_crossing_jsbsim.yaml's keys,
# docs/safety_filter.md, "On the airframe's envelope").
# Measured (ideal sensors): blind, the leader passes F1 at 7.39 m (NMPCF) / 15.98 m (NMPCF-M); avoiding, at
# 50.79 / 48.88 m, its filter having changed 234 / 242 commands, none infeasible (test/unit/test_leader_guard.py).
name: failed_follower_leader_jsbsim
description: failed_follower_leader on J3Cubs; the leader sees and avoids on the Cub's envelope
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
  dt_s: 0.1                # not in the paper
  horizon_steps: 50        # 5 s; not in the paper
  u_max_g: 2.0             # Eq. 17
  a_t_min_mps2: -0.5       # the Cub's envelope (ours): idle at 30 m/s loses 0.53 m/s^2 (docs/jsbsim.md)
  a_t_max_mps2: 0.7        # full throttle at 30 m/s gains 0.74 m/s^2
  a_n_max_mps2: 9.81       # g tan(45 deg): a 45 deg coordinated turn, inside the autopilot's 50 deg bank limit
  p0_diag: [1.0, 5000.0]   # Table 3: P0 = rho_d diag(1, 5000); R = rho(k)/rho_d diag(rho(k), rho(k))
  collision_radius_m: 30.0 # Sec. 4.2
  collision_buffer_m: 15.0 # ours (the point mass's: 5): a Cub turns at 19 deg/s at most and rolls for a second
  airframe_lag_t_s: 0.6    # ours: the Cub's inner loop in the prediction, a first-order lag (docs/jsbsim.md)
  airframe_lag_n_s: 0.7    #   a_N: it rolls into a turn; with noisy sensing and without these, 15 of 100 NMPCF-M
                           #   flights came below R_c (6.7 m), with them none (38.7 m)
  mu: 10000.0              # not in the paper
  tolerance: 1.0e-7
  max_iterations: 200
  method: lbfgs
  safety_filter: true     # core/safety_filter.py, docs/safety_filter.md
  safety_other_accel_max_mps2: 9.84  # a Cub's: hypot(0.7, 9.81) (the default 2 g: a teammate's disc a Cub cannot leave)
  safety_horizon_s: 3.0    # a Cub's hardest turn moves it 6 m off its line in 1.6 s: 1.5 s backups are too short
sensors:
  range_noise_m: 0.0
  los_noise_deg: 0.0
  dropout_probability: 0.0
  rates: measured
communication:
  failure_at_s: null
truth:
  model: jsbsim
  aircraft: J3Cub          # trims at 30 m/s with throttle 0.57
  altitude_m: 300.0
