# radio.yaml's question on the crossing and four-follower scenarios (crossing.yaml: mission I's slots swapped;
# four_followers.yaml: V, trail and wings, the V mirrored), 1x noise, five radio settings (perfect, latency 1 / 2 s,
# loss 0.5, the Gilbert-Elliott burst), nmpcf and auto on each, nmpcf-m once (the radio does not change it).
# Seeds 0-99, the issue's 100 a cell: 22 cells, 2200 flights, 45 minutes with two workers on a quiet 2-core
# machine (ROBUSTNESS.md).
name: radio_scenarios
description: crossing, four_followers; 1x noise; nmpcf / auto over perfect, latency 1 / 2 s, loss 0.5, burst; nmpcf-m once; seeds 0-99
scenario: [../scenarios/crossing.yaml, ../scenarios/four_followers.yaml]
modes: [nmpcf, nmpcf-m, auto]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: perfect, set: {communication.latency_s: 0.0}}
  - {name: latency 1 s, set: {communication.latency_s: 1.0}, modes: [nmpcf, auto]}
  - {name: latency 2 s, set: {communication.latency_s: 2.0}, modes: [nmpcf, auto]}
  - {name: loss 0.5, set: {communication.loss_probability: 0.5}, modes: [nmpcf, auto]}
  - {name: burst 17 % 1 s, set: {communication.burst: {p_good_to_bad: 0.02, p_bad_to_good: 0.1, loss_bad: 1.0}},
     modes: [nmpcf, auto]}
