# radio.yaml's question on J3Cubs (paper_jsbsim.yaml: JSBSim truth, the Cub's envelope, the airframe lag, the 15 m
# buffer), 1x noise, four radio settings (perfect, latency 1 s, loss 0.5, the Gilbert-Elliott burst), nmpcf and auto
# on each, nmpcf-m once (the radio does not change it). Seeds 0-99: the issue's 100 a cell, 9 cells, 900 flights,
# about 35 min on two workers of a 2-core VM (ROBUSTNESS.md).
name: radio_jsbsim
description: paper_jsbsim (J3Cubs); 1x noise; nmpcf / auto over perfect, latency 1 s, loss 0.5, burst; nmpcf-m once; seeds 0-99
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf, nmpcf-m, auto]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: perfect, set: {communication.latency_s: 0.0}}
  - {name: latency 1 s, set: {communication.latency_s: 1.0}, modes: [nmpcf, auto]}
  - {name: loss 0.5, set: {communication.loss_probability: 0.5}, modes: [nmpcf, auto]}
  - {name: burst 17 % 1 s, set: {communication.burst: {p_good_to_bad: 0.02, p_bad_to_good: 0.1, loss_bad: 1.0}},
     modes: [nmpcf, auto]}
