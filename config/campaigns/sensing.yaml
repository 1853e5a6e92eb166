# Issue 28, item 2: what late and range-dependent measurements cost, and what the compensation of the latency buys
# (docs/sensing.md). paper.yaml, nmpcf-m, 1x noise (1 m, 0.5 deg, 10 % dropout, rates estimated), seeds 0-99; the
# sensing latency 0 / 0.1 / 0.3 s with and without compensation, and the range noise growing as (rho / 70 m)^2
# beyond the slot distance of 70 m (alone, and with 0.1 s of latency): 700 flights.
name: sensing
description: paper; nmpcf-m; 1x noise; sensing latency 0 / 0.1 / 0.3 s with and without compensation, range noise; seeds 0-99
scenario: ../scenarios/paper.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: latency 0 s, set: {sensors.latency_s: 0.0}}
  - {name: latency 0.1 s, set: {sensors.latency_s: 0.1}}
  - {name: latency 0.1 s uncompensated, set: {sensors.latency_s: 0.1, sensors.latency_compensation: false}}
  - {name: latency 0.3 s, set: {sensors.latency_s: 0.3}}
  - {name: latency 0.3 s uncompensated, set: {sensors.latency_s: 0.3, sensors.latency_compensation: false}}
  - {name: range noise, set: {sensors.range_noise_ref_m: 70.0}}
  - {name: range noise + latency 0.1 s, set: {sensors.range_noise_ref_m: 70.0, sensors.latency_s: 0.1}}
