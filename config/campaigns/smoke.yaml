# A small campaign that any machine flies in about a minute: the paper's scenario cut to 20 s, two noise
# levels, with and without the radio, four seeds. CI flies it on a real Dask scheduler and two workers.
name: smoke
description: paper.yaml, 20 s, ideal and 1x noise, nmpcf and nmpcf-m, seeds 0-3
scenario: ../scenarios/paper.yaml
duration_s: 20.0
modes: [nmpcf, nmpcf-m]
seeds: {start: 0, stop: 4}
noise:
  - {name: ideal}
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
