# Issue 26, items 4-5, with ideal sensors: paper_jsbsim_energy.yaml (the J3Cubs trading height for speed); the same
# file with the throttle only (the trade off, paper_jsbsim.yaml's envelope, no braking term, no closing margin:
# paper_jsbsim.yaml itself); with offset-free tracking; and with offset-free tracking and the Cub's response as a 0.3 s
# command delay instead of the lag (paper_jsbsim_offset_free.yaml's way; under noise the lag kept R_c where the delay
# did not, docs/jsbsim.md). nmpcf, nmpcf-m and auto, seed 0 (ideal sensors: one flight says it all);
# twelve flights, about a minute (docs/jsbsim.md, "Trading height for speed").
name: jsbsim_energy_ideal
description: paper_jsbsim_energy with ideal sensors; throttle only; with offset-free tracking (lag or 0.3 s delay)
scenario: ../scenarios/paper_jsbsim_energy.yaml
modes: [nmpcf, nmpcf-m, auto]
seeds: {start: 0, stop: 1}
variants:
  - {name: "throttle only (paper_jsbsim.yaml)", set: {truth.energy_band_m: 0.0, controller.a_t_min_mps2: -0.5, controller.a_t_max_mps2: 0.7, controller.terminal_braking_weight: 0.0, controller.closing_margin_s: 0.0}}
  - {name: "energy trade (paper_jsbsim_energy.yaml)", set: {truth.model: jsbsim}}
  - {name: "energy trade, offset-free", set: {controller.offset_free: true}}
  - {name: "energy trade, offset-free, 0.3 s delay for the lag", set: {controller.offset_free: true, controller.command_delay_s: 0.3, controller.airframe_lag_t_s: 0.0, controller.airframe_lag_n_s: 0.0}}
