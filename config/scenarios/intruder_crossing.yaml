# The paper's scenario (paper.yaml, without its reference values) with an intruder: X1 flies straight at 40 m/s
# across F1's path, at right angles from F1's right, through the point where F1 is at t = 30 s when F1 does not
# avoid (mu = 0). No intent, no reaction; every follower measures X1 like the leader (range and LOS only).
# Measured (NMPCF-M, ideal sensors): the NMPC's collision term alone keeps X1 at 39.6 m and the filter stays idle;
# with mu = 0, X1 hits F1 (0.0 m) without the filter and passes at 31.7 m with it (30 steps changed, 10 infeasible).
# Across processes too (scripts/run_formation.sh --scenario ...). docs/safety_filter.md, test_encounters.py.
name: intruder_crossing
description: Paper scenario with an intruder X1 crossing F1's path at right angles at 40 m/s, at 30 s, safety filter on
duration_s: 150.0
seed: 0
leader:
  name: leader
  initial: [30.0, 0.0, 120.0, 0.0]     # Table 2: [Vx (m/s), Vy (m/s), X (m), Y (m)]
  acceleration:                        # Eq. 37: a_LT = 3 e^(-t/10) sin t, a_LN = 1 + 10 e^(-t/10) sin t
    tangential: {type: damped_sine, c: 0.0, amplitude: 3.0, tau_s: 10.0, omega_radps: 1.0, phi_rad: 0.0}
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
  p0_diag: [1.0, 5000.0]   # Table 3: P0 = rho_d diag(1, 5000); R = rho(k)/rho_d diag(rho(k), rho(k))
  collision_radius_m: 30.0 # Sec. 4.2
  mu: 10000.0              # not in the paper
  tolerance: 1.0e-7
  max_iterations: 200
  method: lbfgs
  safety_filter: true     # core/safety_filter.py, docs/safety_filter.md
sensors:
  range_noise_m: 0.0
  los_noise_deg: 0.0
  dropout_probability: 0.0
  rates: measured
communication:
  failure_at_s: null
intruders:                 # not in the formation: flown by its profile (none: straight on), no intent, no reaction
  X1: {initial: [-36.9825, 15.2412, 1937.51, 141.4]}   # crosses F1's position at t = 30 s (mu = 0) at right angles
