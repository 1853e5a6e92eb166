# Issue 27: the teammate monitor without a radio. In four_followers_swap.yaml (two pairs cross head-on, each follower's
# NMPC flying up to 2 g) NMPCF-M's followers see a teammate's hard manoeuvre only through its estimate, late or not at
# all. controller.safety_teammate_maneuver_probability raises a teammate also when its track's IMM calls it
# manoeuvring (probability above 0.2). The filter on with teammates at 1 g watched, with and without it; 1x and 2x
# noise, NMPCF-M, seeds 0-29: 120 flights (docs/safety_filter.md, "Without a radio: the IMM's word").
name: teammate_maneuver
description: four_followers_swap, nmpcf-m, 1x / 2x; teammates 1 g watched by the estimate, and by the IMM too; seeds 0-29
scenario: ../scenarios/four_followers_swap.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 30}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
variants:
  - {name: "filter, teammates 1 g watched", set: {controller.safety_filter: true, controller.safety_teammate_accel_max_mps2: 9.81}}
  - {name: "filter, teammates 1 g watched, IMM 0.2", set: {controller.safety_filter: true, controller.safety_teammate_accel_max_mps2: 9.81,
                                                          controller.safety_teammate_maneuver_probability: 0.2}}
