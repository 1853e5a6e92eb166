# Issue 27: the Cub formation without an intruder at 2x and 3x noise, to tell the join's own rate below R_c from the
# filter's: paper_jsbsim.yaml (J3Cubs), NMPCF-M, seeds 0-99; the filter off against the filter as the Cub formation
# flies it best at 1x (the others at a Cub's 9.84 m/s^2 over 3 s backups, the teammates in their envelope box, r =
# 2.5 m/s^2, checked over 1.5 s while no other vehicle is near), and the same box over the full 3 s: 600 flights
# (docs/safety_filter.md, "A teammate's horizon", at 2x and 3x noise).
name: cub_noise_join
description: paper_jsbsim on J3Cubs, 2x / 3x noise, nmpcf-m, seeds 0-99; filter off / box r = 2.5, teammates 1.5 s / 3 s
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
  - {name: 3x, range_noise_m: 3.0, los_noise_deg: 1.5, dropout_probability: 0.3, rates: estimated}
variants:
  - {name: filter off, set: {controller.safety_filter: false}}
  - {name: "box, r = 2.5, teammates 1.5 s", set: {controller.safety_filter: true,
        controller.safety_other_accel_max_mps2: 9.84, controller.safety_horizon_s: 3.0,
        controller.safety_teammate_envelope_residual_mps2: 2.5, controller.safety_teammate_horizon_s: 1.5}}
  - {name: "box, r = 2.5, 3 s", set: {controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84,
        controller.safety_horizon_s: 3.0, controller.safety_teammate_envelope_residual_mps2: 2.5}}
