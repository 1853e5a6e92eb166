# The paper's scenario to 60 s (paper.yaml, without its reference values) with an adversarial intruder: X1 starts
# 500 m behind the leader at 45 m/s and steers at the nearest follower by proportional navigation at 2 g, the bound
# the safety filter assumes of any other vehicle (intruders.<X>.pursuit, core noncooperative.pursuit_command). It is
# faster than the formation (30-35 m/s) and slower than a follower's top speed (60 m/s), and seen from the start:
# the filter's assumptions hold.
# Measured (NMPCF-M, ideal sensors): the NMPC's collision term alone keeps X1 at 34.9 m from F2 and the filter stays
# idle; with mu = 0, X1 hits F2 (0.9 m) without the filter and is kept at 30.95 m with it (74 steps changed, none
# infeasible). Head-on at 45-55 m/s, or at 80 m/s from any side, it is not kept out: test_encounters.py.
# Across processes too (scripts/run_formation.sh --scenario ...). docs/safety_filter.md, test_encounters.py.
name: intruder_pursuit
description: Paper scenario to 60 s with an intruder X1 pursuing the nearest follower at 45 m/s and 2 g, safety filter on
duration_s: 60.0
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
  - {name: II,  start_s: 40.0,  end_s: 60.0,  slots: {F1: {rho_d_m: 70.0, theta_d_deg: 0.0},   F2: {rho_d_m: 140.0, theta_d_deg: 0.0}}}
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
intruders:                 # adversarial: steers at the nearest follower (its true position), no intent
  X1:
    initial: [45.0, 0.0, -500.0, 0.0]
    pursuit: {accel_mps2: 19.62, gain: 4.0}
