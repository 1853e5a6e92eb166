# Issue 28, items 3-5: at what radio latency / loss does the estimate (nmpcf-m) beat the intent (nmpcf, auto)?
# paper_noisy.yaml (1x noise: 1 m, 0.5 deg, 10 % dropout, estimated rates), seeds 0-99 (the sensors' and the
# radio's seed). The radio (config/scenarios/README.md, "A radio that delays and loses"): perfect; latency 1 / 2 s
# with the default age bound intent_max_age_s = 1 s, and 2 s with the bound raised to 3 s; independent loss 0.5 /
# 0.8; one Gilbert-Elliott setting (p_gb 0.02, p_bg 0.1, all lost while bad: 17 % lost in spells of 1 s
# on average). nmpcf-m flies no intent, so only its perfect-radio cell is flown (a lossy or late radio flies it
# bit for bit the same: test/unit/test_campaign_radio.py): 15 cells, 1500 flights, 26 min with one worker on a quiet
# 2-core machine (ROBUSTNESS.md). No latency 0.3 s nor loss 0.3 (flat at 20 seeds: bench/radio_sweep.py).
name: radio
description: paper_noisy; nmpcf / auto over radio latency 0 / 1 / 2 s, loss 0 / 0.5 / 0.8, bursts; nmpcf-m once; seeds 0-99
scenario: ../scenarios/paper_noisy.yaml
modes: [nmpcf, nmpcf-m, auto]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: perfect, set: {communication.latency_s: 0.0}}
  - {name: latency 1 s, set: {communication.latency_s: 1.0}, modes: [nmpcf, auto]}
  - {name: latency 2 s, set: {communication.latency_s: 2.0}, modes: [nmpcf, auto]}
  - {name: "latency 2 s, age bound 3 s", set: {communication.latency_s: 2.0, communication.intent_max_age_s: 3.0},
     modes: [nmpcf, auto]}
  - {name: loss 0.5, set: {communication.loss_probability: 0.5}, modes: [nmpcf, auto]}
  - {name: loss 0.8, set: {communication.loss_probability: 0.8}, modes: [nmpcf, auto]}
  - {name: burst 17 % 1 s, set: {communication.burst: {p_good_to_bad: 0.02, p_bad_to_good: 0.1, loss_bad: 1.0}},
     modes: [nmpcf, auto]}
