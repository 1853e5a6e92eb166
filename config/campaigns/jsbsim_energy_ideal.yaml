# Issue 26, items 4-5, with ideal sensors: paper_jsbsim_energy.yaml (the J3Cubs trading height for speed); the same
# file with the throttle only (the trade off, paper_jsbsim.yaml's envelope, no braking term, no closing margin:
# paper_jsbsim.yaml itself); and with offset-free tracking. nmpcf and nmpcf-m, seed 0 (ideal sensors: one flight
# says it all); six flights, under a minute (docs/jsbsim.md, "Trading height for speed").
name: jsbsim_energy_ideal
description: paper_jsbsim_energy with ideal sensors; throttle only; with offset-free tracking
scenario: ../scenarios/paper_jsbsim_energy.yaml
modes: [nmpcf, nmpcf-m]
seeds: {start: 0, stop: 1}
variants:
  - {name: "throttle only (paper_jsbsim.yaml)", set: {truth.energy_band_m: 0.0, controller.a_t_min_mps2: -0.5, controller.a_t_max_mps2: 0.7, controller.terminal_braking_weight: 0.0, controller.closing_margin_s: 0.0}}
  - {name: "energy trade (paper_jsbsim_energy.yaml)", set: {truth.model: jsbsim}}
  - {name: "energy trade, offset-free", set: {controller.offset_free: true}}
