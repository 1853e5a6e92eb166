# wind.yaml on the J3Cubs (paper_jsbsim.yaml, the Cub's envelope), 20 seeds per cell: 80 JSBSim flights (docs/wind.md).
name: wind_jsbsim
description: paper_jsbsim.yaml, J3Cubs; calm / 5 m/s from N / light / moderate; nmpcf-m; noise 1x; seeds 0-19
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 20}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: calm, set: {wind: null}}
  - {name: 5 m/s from N, set: {wind.north_mps: -5.0}}
  - {name: light, set: {wind.turbulence: light}}
  - {name: moderate, set: {wind.turbulence: moderate}}
