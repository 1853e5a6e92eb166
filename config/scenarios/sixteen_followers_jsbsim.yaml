# 16 J3Cubs in a V (issue 26: across processes in realtime, BENCHMARKS.md). Made by formation-template, then edited:
#   formation-template --followers 16 --shape v --spacing 70 --follower-range 150 --base config/scenarios/paper_jsbsim.yaml --out config/scenarios/sixteen_followers_jsbsim.yaml
# 16 followers: V from 0 s (slots out to 560 m).
# Slot spacing 70 m along each ray; start: mission 1's slots moved back along the leader's
# heading, at its velocity; closest pair at t = 0: 70.0 m (R_c 30 m + margin 10 m = 40 m required).
# The edit: leader.acceleration.normal.c 1.0 -> 0.3 m/s^2. paper_jsbsim's leader ends in a steady turn of radius
# 900 m; a V 560 m wide would need 11-49 m/s across the wing, outside the J3Cub's speeds, and its outer followers
# lost the formation (slot errors 300-550 m, issue 26's notes); at 0.3 (radius 3000 m) they need 24-36 m/s.
name: sixteen_followers_jsbsim
description: paper_jsbsim's leader and controller; 16 followers in V
duration_s: 150.0
seed: 0
leader:
  name: leader
  initial: [30.0, 0.0, 120.0, 0.0]
  acceleration:
    tangential: {type: damped_sine, c: 0.0, amplitude: 0.5, tau_s: 10.0, omega_radps: 1.0, phi_rad: 0.0}
    normal: {type: damped_sine, c: 0.3, amplitude: 10.0, tau_s: 10.0, omega_radps: 1.0, phi_rad: 0.0}
followers:
  F1: {initial: [30.0, 0.0, 0.502525317, -49.497474683]}
  F2: {initial: [30.0, 0.0, 0.502525317, 49.497474683]}
  F3: {initial: [30.0, 0.0, -48.994949366, -98.994949366]}
  F4: {initial: [30.0, 0.0, -48.994949366, 98.994949366]}
  F5: {initial: [30.0, 0.0, -98.492424049, -148.492424049]}
  F6: {initial: [30.0, 0.0, -98.492424049, 148.492424049]}
  F7: {initial: [30.0, 0.0, -147.989898732, -197.989898732]}
  F8: {initial: [30.0, 0.0, -147.989898732, 197.989898732]}
  F9: {initial: [30.0, 0.0, -197.487373415, -247.487373415]}
  F10: {initial: [30.0, 0.0, -197.487373415, 247.487373415]}
  F11: {initial: [30.0, 0.0, -246.984848098, -296.984848098]}
  F12: {initial: [30.0, 0.0, -246.984848098, 296.984848098]}
  F13: {initial: [30.0, 0.0, -296.482322781, -346.482322781]}
  F14: {initial: [30.0, 0.0, -296.482322781, 346.482322781]}
  F15: {initial: [30.0, 0.0, -345.979797464, -395.979797464]}
  F16: {initial: [30.0, 0.0, -345.979797464, 395.979797464]}
missions:
- name: V
  start_s: 0.0
  end_s: 150.0
  slots:
    F1: {rho_d_m: 70.0, theta_d_deg: -45.0}
    F2: {rho_d_m: 70.0, theta_d_deg: 45.0}
    F3: {rho_d_m: 140.0, theta_d_deg: -45.0}
    F4: {rho_d_m: 140.0, theta_d_deg: 45.0}
    F5: {rho_d_m: 210.0, theta_d_deg: -45.0}
    F6: {rho_d_m: 210.0, theta_d_deg: 45.0}
    F7: {rho_d_m: 280.0, theta_d_deg: -45.0}
    F8: {rho_d_m: 280.0, theta_d_deg: 45.0}
    F9: {rho_d_m: 350.0, theta_d_deg: -45.0}
    F10: {rho_d_m: 350.0, theta_d_deg: 45.0}
    F11: {rho_d_m: 420.0, theta_d_deg: -45.0}
    F12: {rho_d_m: 420.0, theta_d_deg: 45.0}
    F13: {rho_d_m: 490.0, theta_d_deg: -45.0}
    F14: {rho_d_m: 490.0, theta_d_deg: 45.0}
    F15: {rho_d_m: 560.0, theta_d_deg: -45.0}
    F16: {rho_d_m: 560.0, theta_d_deg: 45.0}
controller:
  dt_s: 0.1
  horizon_steps: 50
  u_max_g: 2.0
  a_t_min_mps2: -0.5
  a_t_max_mps2: 0.7
  a_n_max_mps2: 9.81
  p0_diag: [1.0, 5000.0]
  collision_radius_m: 30.0
  mu: 10000.0
  tolerance: 1.0e-07
  max_iterations: 200
  method: lbfgs
sensors: {range_noise_m: 0.0, los_noise_deg: 0.0, dropout_probability: 0.0, rates: measured, follower_range_m: 150.0}
communication: {failure_at_s: null}
truth: {model: jsbsim, aircraft: J3Cub, altitude_m: 300.0}
