# Issue 28's target cell: the paper's missions on J3Cubs (paper_jsbsim.yaml: envelope, lag, 15 m buffer), light
# turbulence, 0.1 s of sensing latency, 1x noise (1 m, 0.5 deg, 10 % dropout, estimated rates), NMPCF-M, seeds 0-99;
# with the latency compensated (the default) and not, and (issue 27) compensated with the safety filter on (three ways): 500 flights
# (ROBUSTNESS.md, "A flight test's cell"; docs/safety_filter.md, "On the airframe's envelope").
name: flight_test
description: J3Cubs, light turbulence, 0.1 s sensing latency with and without compensation, 1x noise, nmpcf-m, seeds 0-99
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: "light, 0.1 s compensated", set: {wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light}, sensors.latency_s: 0.1}}
  - {name: "light, 0.1 s uncompensated", set: {wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light}, sensors.latency_s: 0.1, sensors.latency_compensation: false}}
  # issue 27: the safety filter on the envelope (docs/safety_filter.md, "On the airframe's envelope"): the compensated
  # cell with the filter between the NMPC and the airframe, as the filter assumes any other vehicle (2 g)
  - {name: "light, 0.1 s compensated, filter", set: {wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light}, sensors.latency_s: 0.1, controller.safety_filter: true}}
  # ... and with the filter's bound on the others' acceleration at the Cub's envelope, hypot(0.7, 9.81) = 9.84 m/s^2
  # (every vehicle of this cell is a J3Cub, the leader too) instead of the 2 g it assumes of an unknown vehicle
  - {name: "light, 0.1 s compensated, filter, others as Cubs", set: {wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light}, sensors.latency_s: 0.1, controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84}}
  # ... and with backups of 3 s, not 1.5: a Cub turns at 0.33 rad/s and rolls for 0.7 s, so in 1.5 s its hardest
  # turn moves it 5-11 m off its path, not enough to leave any disc (docs/safety_filter.md, "On the airframe's envelope")
  - {name: "light, 0.1 s compensated, filter, others as Cubs, 3 s backups", set: {wind: {north_mps: 0.0, east_mps: 0.0, turbulence: light}, sensors.latency_s: 0.1, controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84, controller.safety_horizon_s: 3.0}}
