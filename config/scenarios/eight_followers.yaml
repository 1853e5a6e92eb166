# Eight followers (the realtime latency benchmark of scripts/bench_ros.sh): a V of four per side, then a
# narrower V. Same leader and controller as the paper; slots at least 70 m apart along each side.
name: eight_followers
description: Paper leader (Eq. 37) with eight followers in a V, then a narrower V
duration_s: 150.0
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
  F5: {initial: [30.0, 0.0, -150.0, -500.0]}
  F6: {initial: [30.0, 0.0, -150.0, 500.0]}
  F7: {initial: [30.0, 0.0, -250.0, -650.0]}
  F8: {initial: [30.0, 0.0, -250.0, 650.0]}
missions:
  - name: V
    start_s: 0.0
    end_s: 80.0
    slots:
      F1: {rho_d_m: 70.0, theta_d_deg: -45.0}
      F2: {rho_d_m: 70.0, theta_d_deg: 45.0}
      F3: {rho_d_m: 140.0, theta_d_deg: -45.0}
      F4: {rho_d_m: 140.0, theta_d_deg: 45.0}
      F5: {rho_d_m: 210.0, theta_d_deg: -45.0}
      F6: {rho_d_m: 210.0, theta_d_deg: 45.0}
      F7: {rho_d_m: 280.0, theta_d_deg: -45.0}
      F8: {rho_d_m: 280.0, theta_d_deg: 45.0}
  - name: narrow V
    start_s: 80.0
    end_s: 150.0
    slots:
      F1: {rho_d_m: 70.0, theta_d_deg: -30.0}
      F2: {rho_d_m: 70.0, theta_d_deg: 30.0}
      F3: {rho_d_m: 140.0, theta_d_deg: -30.0}
      F4: {rho_d_m: 140.0, theta_d_deg: 30.0}
      F5: {rho_d_m: 210.0, theta_d_deg: -30.0}
      F6: {rho_d_m: 210.0, theta_d_deg: 30.0}
      F7: {rho_d_m: 280.0, theta_d_deg: -30.0}
      F8: {rho_d_m: 280.0, theta_d_deg: 30.0}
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
