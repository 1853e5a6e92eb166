# Issue 27 on JSBSim truth with an intruder: intruder_crossing_jsbsim.yaml (a J3Cub X1 at 40 m/s across F1's path at
# right angles; the team's filter on the Cub's envelope and lag, the others bounded at a Cub's 9.84 m/s^2, 3 s
# backups), 1x noise (1 m, 0.5 deg, 10 % dropout, estimated rates), NMPCF-M, seeds 0-99: as shipped (the NMPC's
# collision term and the filter), the filter off (the term alone), and the filter alone (mu = 0): 300 flights; and as
# shipped with the teammates in their envelope box (r = 2.5 m/s^2) kept for 1.5 s while X1 is not near, every vehicle
# for the 3 s backups once it is; and both with the NMPC's command flown where no command keeps the barrier
# (controller.safety_best_effort: command) (docs/safety_filter.md, "Intruders", "A teammate's horizon"); the filter
# off and the last variant again in light turbulence with 0.1 s of sensing latency (compensated); and both with X1 at
# 30 m/s, no faster than the Cubs, through the same crossing point at the same time (inside the filter's assumptions).
name: jsbsim_intruders
description: intruder_crossing_jsbsim on J3Cubs, 1x noise, nmpcf-m, seeds 0-99; as shipped / filter off / filter alone
scenario: ../scenarios/intruder_crossing_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: as shipped, set: {controller.safety_filter: true}}
  - {name: filter off, set: {controller.safety_filter: false}}
  - {name: filter alone (mu = 0), set: {controller.mu: 0.0}}
  - {name: "teammates: box, 1.5 s", set: {controller.safety_filter: true,
        controller.safety_teammate_envelope_residual_mps2: 2.5, controller.safety_teammate_horizon_s: 1.5}}
  - {name: "as shipped, best effort: command", set: {controller.safety_filter: true,
        controller.safety_best_effort: command}}
  - {name: "teammates: box, 1.5 s, best effort: command", set: {controller.safety_filter: true,
        controller.safety_teammate_envelope_residual_mps2: 2.5, controller.safety_teammate_horizon_s: 1.5,
        controller.safety_best_effort: command}}
  - {name: "filter off, light turbulence, 0.1 s", set: {controller.safety_filter: false,
        wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light}, sensors.latency_s: 0.1}}
  - {name: "teammates: box, 1.5 s, best effort: command, light turbulence, 0.1 s", set: {controller.safety_filter: true,
        controller.safety_teammate_envelope_residual_mps2: 2.5, controller.safety_teammate_horizon_s: 1.5,
        controller.safety_best_effort: command, wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light},
        sensors.latency_s: 0.1}}
  - {name: "X1 at 30 m/s, filter off", set: {controller.safety_filter: false,
        intruders: {X1: {initial: [-28.654, 8.8853, 1608.77, 356.87]}}}}
  - {name: "X1 at 30 m/s, teammates: box, 1.5 s, best effort: command", set: {controller.safety_filter: true,
        controller.safety_teammate_envelope_residual_mps2: 2.5, controller.safety_teammate_horizon_s: 1.5,
        controller.safety_best_effort: command, intruders: {X1: {initial: [-28.654, 8.8853, 1608.77, 356.87]}}}}
  - {name: "X1 at 30 m/s, as shipped", set: {controller.safety_filter: true,
        intruders: {X1: {initial: [-28.654, 8.8853, 1608.77, 356.87]}}}}
  - {name: "X1 at 30 m/s, teammates: box, 1.5 s", set: {controller.safety_filter: true,
        controller.safety_teammate_envelope_residual_mps2: 2.5, controller.safety_teammate_horizon_s: 1.5,
        intruders: {X1: {initial: [-28.654, 8.8853, 1608.77, 356.87]}}}}
