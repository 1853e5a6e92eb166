# Issue 27: the safety filter's 1 g teammate bound where teammates fly harder. four_followers_swap.yaml (two pairs
# cross head-on) and v_to_echelon.yaml (eight followers change from a V to an echelon at 60 s), each follower's NMPC
# flying up to 2 g; the filter on with every vehicle at 2 g against teammates at 1 g, watched
# (core.teammate_monitor: a teammate seen flying harder gets 2 g back for T_b); 1x and 2x noise, NMPCF (the intents
# say what the teammates plan) and NMPCF-M (only the estimate does). Seeds 0-29: 480 flights (docs/safety_filter.md).
name: teammate_bound
description: four_followers_swap, v_to_echelon; filter 2 g / teammates 1 g watched; noise 1x / 2x; nmpcf / nmpcf-m; seeds 0-29
scenario: [../scenarios/four_followers_swap.yaml, ../scenarios/v_to_echelon.yaml]
modes: [nmpcf, nmpcf-m]
seeds: {start: 0, stop: 30}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
variants:
  - {name: "filter, every vehicle 2 g", set: {controller.safety_filter: true, controller.safety_teammate_accel_max_mps2: null}}
  - {name: "filter, teammates 1 g watched", set: {controller.safety_filter: true, controller.safety_teammate_accel_max_mps2: 9.81}}
