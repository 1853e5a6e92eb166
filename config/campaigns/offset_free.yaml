# Offset-free slot tracking under noisy sensing (docs/offset_free.md): paper_jsbsim.yaml flown by J3Cubs, the keys off
# (the scenario as it is) and on (the three keys of paper_jsbsim_offset_free.yaml); nmpcf and nmpcf-m; 1x noise
# (1 m, 0.5 deg, 10 % dropout, rates estimated); seeds 0-9: 40 flights (about 5 s each in-process).
name: offset_free
description: paper_jsbsim on J3Cubs, offset-free keys off and on; nmpcf / nmpcf-m; 1x noise; seeds 0-9
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf, nmpcf-m]
seeds: {start: 0, stop: 10}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: paper, set: {controller.offset_free: false}}
  - {name: offset_free, set: {controller.offset_free: true, controller.terminal_braking_weight: 3000.0,
                              controller.command_delay_s: 0.3}}
