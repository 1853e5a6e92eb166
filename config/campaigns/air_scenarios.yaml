# Issue 28, item 4: the crossing and four-follower scenarios (point mass) over the wind and sensing axes that
# wind.yaml and sensing.yaml fly on the paper: 5 m/s steady from the north, light and moderate MIL-F-8785C
# turbulence, sensing latency 0.1 / 0.3 s (compensated) and the range noise growing as (rho / 70 m)^2. NMPCF and
# NMPCF-M on each: the intent against the estimate (auto@20 is NMPCF-M from 20 s on: robustness.yaml's cells put it
# within 0.03 m of NMPCF-M at p90). The calm cells are robustness.yaml's 1x cells. 1x noise, seeds 0-99: 24 cells,
# 2400 flights (ROBUSTNESS.md).
name: air_scenarios
description: crossing, four_followers; 1x noise; nmpcf / nmpcf-m; 5 m/s wind, light / moderate turbulence, sensing latency 0.1 / 0.3 s, range noise; seeds 0-99
scenario: [../scenarios/crossing.yaml, ../scenarios/four_followers.yaml]
modes: [nmpcf, nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: 5 m/s from N, set: {wind.north_mps: -5.0}}
  - {name: light, set: {wind.turbulence: light}}
  - {name: moderate, set: {wind.turbulence: moderate}}
  - {name: latency 0.1 s, set: {sensors.latency_s: 0.1}}
  - {name: latency 0.3 s, set: {sensors.latency_s: 0.3}}
  - {name: range noise, set: {sensors.range_noise_ref_m: 70.0}}
