# paper_jsbsim.yaml with the J3Cub's autopilot trading height for speed (TECS's split, core/truth/autopilot.py):
# what the throttle cannot give of a commanded a_T comes from a dive or a zoom climb within 40 m of the held 300 m,
# and the height is paid back with the throttle's margin. The controller's a_T envelope is then +-1.0 m/s^2 instead
# of the throttle's -0.5 / +0.7: mission I's join, which takes the whole 40 s on the throttle alone, ends within 3 m
# (docs/jsbsim.md, "Trading height for speed"). With the wider envelope the joins close faster, and the braking-aware
# terminal term (docs/offset_free.md) keeps them from overshooting: without it one NMPCF-M flight of 100 came within
# 23 m of the leader under noise. In light turbulence with 0.1 s of sensing latency the two followers, braking at
# -1.0 m/s^2 into mission II's trail from either side, closed at 40 m/s and passed 3.7 m apart: the collision penalty
# now grows with the closing speed (closing_margin_s: 0.5). Everything else, the leader too, as paper_jsbsim.yaml:
# the leader's profile asks no more than the throttle gives and so never trades.
name: paper_jsbsim_energy
description: paper_jsbsim with the Cubs trading height for speed (a_T envelope +-1.0 m/s^2, 40 m of height)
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
  a_t_min_mps2: -1.0       # the Cub's throttle gives -0.5; a zoom climb the rest (truth.energy_band_m)
  a_t_max_mps2: 1.0        # the Cub's throttle gives +0.7; a dive the rest
  a_n_max_mps2: 9.81       # g tan(45 deg): a 45 deg coordinated turn, inside the autopilot's 50 deg bank limit
  p0_diag: [1.0, 5000.0]   # Table 3: P0 = rho_d diag(1, 5000); R = rho(k)/rho_d diag(rho(k), rho(k))
  collision_radius_m: 30.0 # Sec. 4.2
  collision_buffer_m: 15.0 # ours (the point mass's: 5): a Cub turns at 19 deg/s at most and rolls for a second
  airframe_lag_t_s: 0.6    # ours: the Cub's inner loop in the prediction, a first-order lag (docs/jsbsim.md)
  airframe_lag_n_s: 0.7    #   a_N: it rolls into a turn; with noisy sensing and without these, 15 of 100 NMPCF-M
                           #   flights came below R_c (6.7 m), with them none (38.7 m)
  terminal_braking_weight: 1000.0  # ours (docs/offset_free.md): x rho_d; off in paper_jsbsim.yaml
  closing_margin_s: 0.5    # ours: the penalty radius grows by 0.5 s x the closing speed (40 m/s: 20 m)
  mu: 10000.0              # not in the paper
  tolerance: 1.0e-7
  max_iterations: 200
  method: lbfgs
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
  energy_band_m: 40.0      # the height the speed may borrow, above or below 300 m
