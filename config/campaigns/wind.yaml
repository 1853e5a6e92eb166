# The paper's missions in wind on the point mass (docs/wind.md): NMPCF-M, 1x noise (ROBUSTNESS.md's), 100 seeds
# per cell: calm, 5 m/s steady from the north, light and moderate MIL-F-8785C turbulence (in still air) = 400
# flights. The seed draws the sensor noise and the gusts.
name: wind
description: paper.yaml, point mass; calm / 5 m/s from N / light / moderate; nmpcf-m; noise 1x; seeds 0-99
scenario: ../scenarios/paper.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: calm, set: {wind: null}}
  - {name: 5 m/s from N, set: {wind.north_mps: -5.0}}
  - {name: light, set: {wind.turbulence: light}}
  - {name: moderate, set: {wind.turbulence: moderate}}
