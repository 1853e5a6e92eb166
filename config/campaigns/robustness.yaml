# The NMPCF-M robustness campaign of ROBUSTNESS.md on Dask: 3 scenarios x 2 noise levels x 3 modes x 100 seeds
# = 1800 flights, the same flights as `python -m nmpc_formation.cli.robustness` (a test checks a few).
# The radio: nmpcf flies intents throughout, nmpcf-m never has them, auto@20 loses them at 20 s.
name: robustness
description: paper, four_followers, crossing; noise 1x and 2x; nmpcf / nmpcf-m / auto@20; seeds 0-99
scenario: [../scenarios/paper.yaml, ../scenarios/four_followers.yaml, ../scenarios/crossing.yaml]
modes: [nmpcf, nmpcf-m, auto@20]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.1, rates: estimated}
