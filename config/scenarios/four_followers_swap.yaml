# four_followers.yaml to 110 s with the safety filter on: from 100 s the V is mirrored, every follower changes
# side and F3 and F4 fly head-on through each other's paths (the head-on swap). The NMPC's collision term keeps them
# apart alone; the filter is the layer that does not depend on it.
# Measured (NMPCF-M, ideal sensors): closest pair 35.0 m with the filter (27 steps changed, 13 infeasible), 35.5 m
# without; with mu = 0, 1.2 m without the filter and 31.4 m with it (242 changed, 20 infeasible).
# Across processes too (scripts/run_formation.sh --scenario ...). docs/safety_filter.md, test_encounters.py.
name: four_followers_swap
description: four_followers.yaml to its head-on swap (110 s), safety filter on
duration_s: 110.0       # the swap is at 100-110 s
seed: 0
leader:
  name: leader
  initial: [30.0, 0.0, 120.0, 0.0]
  acceleration:
    tangential: {type: damped_sine, c: 0.0, amplitude: 3.0, tau_s: 10.0, omega_radps: 1.0, phi_rad: 0.0}
    normal:     {type: damped_sine, c: 1.0, amplitude: 10.0, tau_s: 10.0, omega_radps: 1.0, phi_rad: 0.0}
followers:
  F1: {initial: [30.0, 0.0, 50.0, -200.0]}
  F2: {initial: [30.0, 0.0, 50.0, 200.0]}
  F3: {initial: [30.0, 0.0, -50.0, -350.0]}
  F4: {initial: [30.0, 0.0, -50.0, 350.0]}
missions:
  - name: V
    start_s: 0.0
    end_s: 40.0
    slots:
      F1: {rho_d_m: 70.0, theta_d_deg: -45.0}
      F2: {rho_d_m: 70.0, theta_d_deg: 45.0}
      F3: {rho_d_m: 140.0, theta_d_deg: -45.0}
      F4: {rho_d_m: 140.0, theta_d_deg: 45.0}
  - name: trail and wings
    start_s: 40.0
    end_s: 100.0
    slots:
      F1: {rho_d_m: 70.0, theta_d_deg: 0.0}
      F2: {rho_d_m: 140.0, theta_d_deg: 0.0}
      F3: {rho_d_m: 110.0, theta_d_deg: -40.0}
      F4: {rho_d_m: 110.0, theta_d_deg: 40.0}
  - name: mirrored V
    start_s: 100.0
    end_s: 110.0
    slots:
      F1: {rho_d_m: 70.0, theta_d_deg: 45.0}
      F2: {rho_d_m: 70.0, theta_d_deg: -45.0}
      F3: {rho_d_m: 140.0, theta_d_deg: 45.0}
      F4: {rho_d_m: 140.0, theta_d_deg: -45.0}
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
  safety_filter: true     # core/safety_filter.py, docs/safety_filter.md
