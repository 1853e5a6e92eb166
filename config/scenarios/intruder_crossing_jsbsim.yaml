# paper_jsbsim.yaml (the paper's missions flown by JSBSim J3Cubs, the Cub's envelope, lag and buffer in the controller)
# with an intruder: X1, a J3Cub too (truth.aircraft; trimmed at its own 40 m/s, behind its own autopilot), flies
# straight across F1's path, at right angles from F1's right, through the point where F1 is at t = 30 s in this
# scenario's NMPCF-M flight with ideal sensors when F1 does not avoid (mu = 0): intruder_crossing.yaml on the Cubs.
# No intent, no reaction; every follower measures X1 like the leader (range and LOS only). The safety filter is on,
# with what a team of Cubs needs (docs/safety_filter.md, "On the airframe's envelope"): the others bounded at a Cub's
# 9.84 m/s^2 and 3 s backups. Measured (ideal sensors, whole flight): X1's closest approach 49.6-52.3 m as shipped in
# every mode; the filter alone (mu = 0) 30.1-37.3 m; neither 1.5-5.0 m; the NMPC alone in auto 29.7 m (below R_c).
# On 1x noise (config/campaigns/jsbsim_intruders.yaml, NMPCF-M, 100 seeds) this filter is infeasible in every flight
# and 7 of 100 come below R_c, against 2 with the filter off: on noisy sensing fly it with safety_filter: false
# (or safety_teammate_horizon_s: 1.5 and safety_best_effort: command: 2 of 100, the filter off's two).
# docs/safety_filter.md, "Intruders".
name: intruder_crossing_jsbsim
description: paper_jsbsim with an intruder J3Cub X1 crossing F1's path at right angles at 40 m/s, at 30 s
duration_s: 150.0
seed: 0
leader:
  name: leader
  initial: [30.0, 0.0, 120.0, 0.0]     # Table 2: [Vx (m/s), Vy (m/s), X (m), Y (m)]
  acceleration:                        # Eq. 37 but a_LT = 0.5 e^(-t/10) sin t; a_LN = 1 + 10 e^(-t/10) sin t
    tangential: {type: damped_sine, c: 0.0, amplitude: 0.5, tau_s: 10.0, omega_radps: 1.0, phi_rad: 0.0}  # paper: 3.0
    normal:     {type: damped_sine, c: 1.0, amplitude: 10.0, tau_s: 10.0, omega_radps: 1.0, phi_rad: 0.0}
followers:
  F1: {initial: [30.0, 0.0, 50.0, -200.0]}
  F2: {initial: [30.0, 0.0, 50.0, 200.0]}
missions:                              # Table 1, slots in the L-frame: theta = gamma_L - lambda
  - {name: I,   start_s: 0.0,   end_s: 40.0,  slots: {F1: {rho_d_m: 70.0, theta_d_deg: -45.0}, F2: {rho_d_m: 70.0,  theta_d_deg: 45.0}}}
  - {name: II,  start_s: 40.0,  end_s: 100.0, slots: {F1: {rho_d_m: 70.0, theta_d_deg: 0.0},   F2: {rho_d_m: 140.0, theta_d_deg: 0.0}}}
  - {name: III, start_s: 100.0, end_s: 150.0, slots: {F1: {rho_d_m: 70.0, theta_d_deg: 45.0},  F2: {rho_d_m: 70.0,  theta_d_deg: -45.0}}}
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
intruders:                 # not in the formation: flown by its profile (none: straight on), no intent, no reaction
  X1: {initial: [-38.2053, 11.847, 1895.31, 268.01]}   # crosses F1's position at t = 30 s (mu = 0) at right angles
