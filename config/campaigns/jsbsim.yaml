# Issue 26, item 5: what the airframe costs under noisy sensing. paper_jsbsim.yaml (the paper's missions, the
# leader's a_T amplitude 0.5 m/s^2, the J3Cub's envelope, lag and collision buffer in the controller) flown by
# J3Cubs, by J3Cubs with the controller that knows only the envelope (the lag and the 15 m buffer off: the file
# before they were added), and by the point mass with the same envelope; nmpcf and nmpcf-m; 1x noise (1 m,
# 0.5 deg, 10 % dropout); seeds 0-99: 600 flights (docs/jsbsim.md, "The airframe's lag in the prediction").
name: jsbsim
description: paper_jsbsim on J3Cubs (with and without the lag and buffer) and on the point mass; nmpcf / nmpcf-m; 1x noise; seeds 0-99
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf, nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: J3Cub, set: {truth.model: jsbsim}}
  - {name: "J3Cub, envelope only", set: {truth.model: jsbsim, controller.airframe_lag_t_s: 0.0, controller.airframe_lag_n_s: 0.0, controller.collision_buffer_m: 5.0}}
  - {name: point_mass, set: {truth.model: point_mass}}
