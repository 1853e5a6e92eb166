# Issue 27's "no false alarms" case with and without the safety filter (docs/safety_filter.md, the default): the
# paper's scenario from perturbed starts (20 m, 5 deg), 2x noise with 20 % dropout, auto@20 (the radio lost at
# 20 s), seeds 0-39. Seed 5 is the issue's flight (F2 brakes at -2 g for its estimate of F1 and ends 166 m off).
# 80 flights, about 2 min of CPU (point mass).
name: safety_false_alarms
description: paper, perturbed starts 20 m / 5 deg, 2x noise, 20 % dropout, auto@20; the filter on / off; seeds 0-39
scenario: ../scenarios/paper.yaml
modes: [auto@20]
seeds: {start: 0, stop: 40}
noise:
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
initial_perturbation: [{position_sigma_m: 20.0, heading_sigma_deg: 5.0}]
variants:
  - {name: filter on, set: {controller.safety_filter: true}}
  - {name: filter off, set: {controller.safety_filter: false}}
