# Issues 27 and 28: how agile the tracker's manoeuvring model must be. bench/track_consistency.py found the only
# air_scenarios flight below R_c (four_followers, 0.3 s sensing latency, NMPCF-M, seed 3) to be a track that lost
# its vehicle: F2 flew bang-bang 2 g in the swap, the IMM's manoeuvring model (30 m^2/s^5: 1.7 m/s^2 a step) lagged,
# the gate refused the true measurements for five steps and the 0.3 s prediction carried the error to 27 m (5.7
# sigma). This flies the shipped 30 against 300 m^2/s^5 (5.5 m/s^2 a step), with and without that latency, on the
# three scenarios the latency campaigns fly, and 300 for the tracks of every vehicle but the leader only
# (estimator.others_maneuver_jerk_psd_m2ps5). 1x noise, NMPCF-M, seeds 0-29: 540 flights (ROBUSTNESS.md).
name: tracker_agility
description: manoeuvring model 30 / 300 m^2/s^5 (all tracks, or all but the leader's), sensing latency 0 / 0.3 s; paper, crossing, four_followers; 1x; nmpcf-m
scenario: [../scenarios/paper.yaml, ../scenarios/crossing.yaml, ../scenarios/four_followers.yaml]
modes: [nmpcf-m]
seeds: {start: 0, stop: 30}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: psd 30 (shipped), set: {estimator.maneuver_jerk_psd_m2ps5: 30.0}}
  - {name: psd 300, set: {estimator.maneuver_jerk_psd_m2ps5: 300.0}}
  - {name: psd 30 latency 0.3 s, set: {estimator.maneuver_jerk_psd_m2ps5: 30.0, sensors.latency_s: 0.3}}
  - {name: psd 300 latency 0.3 s, set: {estimator.maneuver_jerk_psd_m2ps5: 300.0, sensors.latency_s: 0.3}}
  # the agile model for the teammates' and intruders' tracks only: the leader's, the slot's reference, keeps 30
  - {name: others psd 300, set: {estimator.others_maneuver_jerk_psd_m2ps5: 300.0}}
  - {name: others psd 300 latency 0.3 s, set: {estimator.others_maneuver_jerk_psd_m2ps5: 300.0, sensors.latency_s: 0.3}}
