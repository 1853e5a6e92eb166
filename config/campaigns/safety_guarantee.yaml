# The safety filter's guarantee over 100 seeds a cell (issue 27): the paper's scenario and the six encounters with the
# NMPC's collision term off (mu = 0), so that only the filter keeps the vehicles apart, on noisy sensors 1x, 2x and
# 3x (range 1 m, LOS 0.5 deg, 10 % dropout, times 1, 2, 3; rates estimated), NMPCF-M, point mass: 2100 flights, the
# 'filter alone' cells of safety.yaml at 100 seeds (docs/safety_filter.md).
name: safety_guarantee
description: paper and the issue 27 encounters; the filter alone (mu = 0); noise 1x / 2x / 3x; nmpcf-m; seeds 0-99
scenario: [../scenarios/paper.yaml, ../scenarios/intruder_head_on.yaml, ../scenarios/intruder_crossing.yaml,
           ../scenarios/intruder_overtaking.yaml, ../scenarios/intruder_pursuit.yaml, ../scenarios/failed_follower.yaml,
           ../scenarios/four_followers_swap.yaml]
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
  - {name: 3x, range_noise_m: 3.0, los_noise_deg: 1.5, dropout_probability: 0.3, rates: estimated}
variants:
  - {name: filter alone, set: {controller.safety_filter: true, controller.mu: 0.0}}
