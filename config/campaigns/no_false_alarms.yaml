# Issue 27's "no false alarms" at the issue's size: the paper's scenario from perturbed starts (20 m, 5 deg), 2x noise
# with 20 % dropout, auto@20 (the radio lost at 20 s), seeds 0-999 (seed 5 is the issue's flight: F2 brakes and turns
# at 2 g for its estimate of F1 and ends mission II 166 m off). Five variants: the NMPC as shipped (the others'
# estimated accelerations fade over the horizon with the leader's 10 s), the NMPC's collision term calibrated to what
# is likely (the others' fade in 1 s: their estimate's error lives about half a second, bench/estimate_persistence.py),
# that with the safety filter on (every other vehicle bounded at 2 g), and with the filter bounding its teammates at
# 1 g from the end of the commanded step on; and that with the teammates also watched by their tracks' IMM
# (safety_teammate_maneuver_probability 0.2). 5000 flights, about 125 min of CPU (point mass). docs/safety_filter.md.
name: no_false_alarms
description: paper, perturbed starts 20 m / 5 deg, 2x noise, 20 % dropout, auto@20; others' tau 10 s / 1 s, the filter off / on / on with teammates at 1 g
scenario: ../scenarios/paper.yaml
modes: [auto@20]
seeds: {start: 0, stop: 1000}
noise:
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
initial_perturbation: [{position_sigma_m: 20.0, heading_sigma_deg: 5.0}]
variants:
  - {name: as shipped, set: {estimator.others_maneuver_tau_s: null}}
  - {name: others tau 1 s, set: {estimator.others_maneuver_tau_s: 1.0}}
  - {name: others tau 1 s + filter, set: {estimator.others_maneuver_tau_s: 1.0, controller.safety_filter: true}}
  - {name: others tau 1 s + filter (teammates 1 g), set: {estimator.others_maneuver_tau_s: 1.0, controller.safety_filter: true,
                                                         controller.safety_teammate_accel_max_mps2: 9.81}}
  - {name: others tau 1 s + filter (teammates 1 g) + IMM 0.2, set: {estimator.others_maneuver_tau_s: 1.0, controller.safety_filter: true,
                                                                   controller.safety_teammate_accel_max_mps2: 9.81,
                                                                   controller.safety_teammate_maneuver_probability: 0.2}}
