# Issue 26, item 5: what the airframe costs under noisy sensing. paper_jsbsim.yaml (the paper's missions, the
# leader's a_T amplitude 0.5 m/s^2, the J3Cub's envelope in the controller) flown by J3Cubs and by the point mass
# with the same envelope; nmpcf and nmpcf-m; 1x noise (1 m, 0.5 deg, 10 % dropout); seeds 0-99: 400 flights.
name: jsbsim
description: paper_jsbsim on J3Cubs and on the point mass (same envelope); nmpcf / nmpcf-m; 1x noise; seeds 0-99
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf, nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: J3Cub, set: {truth.model: jsbsim}}
  - {name: point_mass, set: {truth.model: point_mass}}
