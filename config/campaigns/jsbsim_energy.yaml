# Issues 26 and 28: the J3Cubs trading height for speed (paper_jsbsim_energy.yaml: the autopilot's energy trade,
# 40 m of height, the controller's a_T envelope +-1.0 m/s^2, the braking-aware terminal term, the closing margin),
# 1x noise (1 m, 0.5 deg, 10 % dropout, estimated rates), seeds 0-99: issue 26's floor (noisy NMPCF-M p90 <= 3 m at
# every mission's end, 0 runs below R_c) with NMPCF beside it; and issue 28's flight-test cell (light turbulence,
# 0.1 s of sensing latency, with and without its compensation) on the same airframes: 400 flights, about 20 minutes
# on two workers (docs/jsbsim.md, "Trading height for speed"; ROBUSTNESS.md, "A flight test's cell"). The rows
# without the closing margin and without the braking term were flown from this file at commit d88f621.
name: jsbsim_energy
description: J3Cubs trading height for speed; nmpcf / nmpcf-m, 1x noise; the flight-test cell; seeds 0-99
scenario: ../scenarios/paper_jsbsim_energy.yaml
modes: [nmpcf, nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: "J3Cub, energy trade", set: {truth.model: jsbsim}}
  - {name: "light, 0.1 s compensated", modes: [nmpcf-m], set: {wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light}, sensors.latency_s: 0.1}}
  - {name: "light, 0.1 s uncompensated", modes: [nmpcf-m], set: {wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light}, sensors.latency_s: 0.1, sensors.latency_compensation: false}}
