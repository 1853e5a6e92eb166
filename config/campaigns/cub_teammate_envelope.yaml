# Issue 27: the Cub filter on noisy tracks, teammates in the envelope (controller.safety_teammate_envelope_residual_mps2,
# core.reach): paper_jsbsim.yaml (J3Cubs, the Cub's envelope and lag), 1x noise (1 m, 0.5 deg, 10 % dropout,
# estimated rates), NMPCF-M, the followers' filter as the Cub scenarios ship it (the others at a Cub's 9.84 m/s^2,
# 3 s backups): the filter off, the disc alone, and the disc with each teammate's envelope box grown by a residual of
# 1.25 and 2.5 m/s^2 (bench/reach_consistency.py: what still air and light turbulence need); and with the teammates
# kept for 1.5 s only (controller.safety_teammate_horizon_s), the intruders' 3 s backups unchanged: the disc, and the
# box at 1.25 and 2.5 m/s^2. docs/safety_filter.md, "Teammates in the envelope" and "A teammate's horizon".
name: cub_teammate_envelope
description: paper_jsbsim on J3Cubs, 1x noise, nmpcf-m; filter off / disc / envelope box r = 1.25, 2.5 m/s^2; teammates 1.5 s
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: filter off, set: {controller.safety_filter: false}}
  - {name: disc, set: {controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84,
                       controller.safety_horizon_s: 3.0}}
  - {name: "box, r = 1.25", set: {controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84,
                                  controller.safety_horizon_s: 3.0, controller.safety_teammate_envelope_residual_mps2: 1.25}}
  - {name: "box, r = 2.5", set: {controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84,
                                 controller.safety_horizon_s: 3.0, controller.safety_teammate_envelope_residual_mps2: 2.5}}
  - {name: "disc, teammates 1.5 s", set: {controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84,
                                         controller.safety_horizon_s: 3.0, controller.safety_teammate_horizon_s: 1.5}}
  - {name: "box, r = 1.25, teammates 1.5 s", set: {controller.safety_filter: true,
        controller.safety_other_accel_max_mps2: 9.84, controller.safety_horizon_s: 3.0,
        controller.safety_teammate_envelope_residual_mps2: 1.25, controller.safety_teammate_horizon_s: 1.5}}
  - {name: "box, r = 2.5, teammates 1.5 s", set: {controller.safety_filter: true,
        controller.safety_other_accel_max_mps2: 9.84, controller.safety_horizon_s: 3.0,
        controller.safety_teammate_envelope_residual_mps2: 2.5, controller.safety_teammate_horizon_s: 1.5}}
