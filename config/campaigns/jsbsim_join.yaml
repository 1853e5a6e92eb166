# Issue 26, item 5: mission I's join on the J3Cubs under noise, what was tried. paper_jsbsim.yaml (the Cub's
# envelope, lag and 15 m buffer), NMPCF-M, 1x noise (1 m, 0.5 deg, 10 % dropout, estimated rates), seeds 0-9: ten
# seeds a row, a spread, not a rate (docs/jsbsim.md, "Mission I's join under noise"). 110 flights, about 3 minutes
# on two workers.
name: jsbsim_join
description: paper_jsbsim, NMPCF-M, 1x noise, seeds 0-9; the braking term, offset-free, horizon and estimator variants
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 10}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: paper_jsbsim, set: {truth.model: jsbsim}}
  - {name: braking 1000, set: {controller.terminal_braking_weight: 1000.0}}
  - {name: braking 3000, set: {controller.terminal_braking_weight: 3000.0}}
  - {name: offset-free + braking 3000, set: {controller.offset_free: true, controller.terminal_braking_weight: 3000.0}}
  - {name: horizon 10 s (100 steps), set: {controller.horizon_steps: 100}}
  - {name: horizon 10 s + braking 1000, set: {controller.horizon_steps: 100, controller.terminal_braking_weight: 1000.0}}
  - {name: horizon 10 s (dt 0.2 s), set: {controller.dt_s: 0.2}}
  - {name: manoeuvre jerk 5, set: {estimator.maneuver_jerk_psd_m2ps5: 5.0}}
  - {name: single filter, set: {estimator.maneuver_jerk_psd_m2ps5: 0.0}}
  - {name: estimate decay 3 s, set: {estimator.maneuver_tau_s: 3.0}}
  - {name: estimate decay 30 s, set: {estimator.maneuver_tau_s: 30.0}}
