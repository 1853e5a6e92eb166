# The safety filter's evidence (issue 27, docs/safety_filter.md): the paper's scenario and the shipped encounters,
# each as shipped (the NMPC's collision term mu = 1e4) with the filter on and off, on noisy sensors 1x, 2x and 3x
# (range 1 m, LOS 0.5 deg, 10 % dropout, times 1, 2, 3; rates estimated), NMPCF-M, point mass.
# 100 seeds a cell, the issue's: 7 scenarios x 3 variants x 3 noise levels x 100 = 6300 flights, 134 min on two
# workers (2026-12-25, docs/safety_filter.md; a 10-seed run of 2026-12-24 is docs/data/safety_runs_2026-12-24.jsonl).
# Fewer for a quick look: lower seeds.stop (a rerun flies only the seeds not yet stored). The variant 'filter alone'
# switches the NMPC's collision term off (mu = 0): only the filter keeps the vehicles apart.
name: safety
description: paper and the issue 27 encounters; filter on / off / alone (mu = 0); noise 1x / 2x / 3x; nmpcf-m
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
  - {name: filter on, set: {controller.safety_filter: true}}
  - {name: filter off, set: {controller.safety_filter: false}}
  - {name: filter alone, set: {controller.safety_filter: true, controller.mu: 0.0}}   # the NMPC's collision term off
