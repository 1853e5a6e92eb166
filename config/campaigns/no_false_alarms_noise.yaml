# no_false_alarms.yaml's first and last variants at 1x and 3x noise (issue 27: "1x / 3x noise with the teammate bound in
# the 1,000-flight case"): the paper's scenario from perturbed starts (20 m, 5 deg), auto@20, seeds 0-299. As shipped
# against both layers as no_false_alarms.yaml's fourth variant sets them (the others' estimates fading in 1 s, the
# filter on with its teammates at 1 g, watched): the evidence a change of the defaults needs at every noise level.
# 1200 flights, about 35 minutes on one worker (point mass). docs/safety_filter.md, "No false alarms".
name: no_false_alarms_noise
description: paper, perturbed starts 20 m / 5 deg, auto@20, 1x and 3x noise; as shipped against both layers on
scenario: ../scenarios/paper.yaml
modes: [auto@20]
seeds: {start: 0, stop: 300}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
  - {name: 3x, range_noise_m: 3.0, los_noise_deg: 1.5, dropout_probability: 0.3, rates: estimated}
initial_perturbation: [{position_sigma_m: 20.0, heading_sigma_deg: 5.0}]
variants:
  - {name: as shipped, set: {estimator.others_maneuver_tau_s: null}}
  - {name: others tau 1 s + filter (teammates 1 g), set: {estimator.others_maneuver_tau_s: 1.0, controller.safety_filter: true,
                                                         controller.safety_teammate_accel_max_mps2: 9.81}}
