# Issue 27 on JSBSim truth, inside the filter's assumptions: the crossing J3Cub X1 at 30 m/s (no faster than the
# Cubs; jsbsim_intruders.yaml's "X1 at 30 m/s" variants) at 1x, 2x and 3x noise, NMPCF-M, seeds 0-99: the filter
# off (the NMPC's collision term alone) against the filter with the teammates in their envelope box (r = 2.5 m/s^2)
# checked over 1.5 s while X1 is not near and its default best effort (longest_clear): 600 flights
# (docs/safety_filter.md, "An intruder no faster than the Cubs").
name: jsbsim_intruder_noise
description: intruder_crossing_jsbsim with X1 at 30 m/s, 1x/2x/3x noise, nmpcf-m, seeds 0-99; filter off / on
scenario: ../scenarios/intruder_crossing_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
  - {name: 2x, range_noise_m: 2.0, los_noise_deg: 1.0, dropout_probability: 0.2, rates: estimated}
  - {name: 3x, range_noise_m: 3.0, los_noise_deg: 1.5, dropout_probability: 0.3, rates: estimated}
variants:
  - {name: "X1 at 30 m/s, filter off", set: {controller.safety_filter: false,
        intruders: {X1: {initial: [-28.654, 8.8853, 1608.77, 356.87]}}}}
  - {name: "X1 at 30 m/s, teammates: box, 1.5 s", set: {controller.safety_filter: true,
        controller.safety_teammate_envelope_residual_mps2: 2.5, controller.safety_teammate_horizon_s: 1.5,
        intruders: {X1: {initial: [-28.654, 8.8853, 1608.77, 356.87]}}}}
