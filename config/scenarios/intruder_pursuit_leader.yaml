# The paper's scenario to 60 s (paper.yaml, without its reference values) with an adversarial intruder aimed at the
# leader: X1 starts 500 m behind it at 45 m/s and steers at the leader by proportional navigation at 2 g, the bound
# the safety filter assumes of any other vehicle (intruders.<X>.pursuit.target: leader). The leader has no NMPC and
# flies its profile: its own filter (leader.safety_filter, core/leader_guard.py) is the one layer between it and X1.
# X1 is slower than the leader's top speed (60 m/s) and seen from the start: the filter's assumptions hold.
# Measured (NMPCF-M, ideal sensors): blind, X1 reaches the leader (0.58 m); avoiding, the leader keeps 34.63 m, its
# filter changing 81 commands, none infeasible, and the followers keep 34.57 m. Head-on or abeam at 55 m/s, or at
# 80 m/s from any side, it is not kept out: test_encounters.py, bench/encounters.py --pursuit --target leader.
name: intruder_pursuit_leader
description: Paper scenario to 60 s with an intruder X1 pursuing the leader at 45 m/s and 2 g, the leader sees and avoids
duration_s: 60.0
seed: 0
leader:
  name: leader
  safety_filter: true                  # the leader sees and avoids (core/leader_guard.py)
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
intruders:                 # adversarial: steers at the leader (its true position), no intent
  X1:
    initial: [45.0, 0.0, -500.0, 0.0]
    pursuit: {accel_mps2: 19.62, gain: 4.0, target: leader}
