# Issue 27: the safety filter on the J3Cub's envelope in the calm cell of jsbsim.yaml (its first variant, J3Cub:
# paper_jsbsim.yaml on JSBSim, 1x noise, no wind, no latency), NMPCF-M only, seeds 0-99: without the filter (the
# configuration of jsbsim.yaml's J3Cub nmpcf-m cell), with it (2 g assumed of every other vehicle), and with it
# bounding the others at the Cub's envelope, hypot(0.7, 9.81) = 9.84 m/s^2, with 1.5 s and 3 s backups: 400 flights
# (docs/safety_filter.md, "On the airframe's envelope").
name: jsbsim_safety
description: paper_jsbsim on J3Cubs, calm, 1x noise, nmpcf-m, seeds 0-99; the safety filter off / on / on with Cub-bounded others
scenario: ../scenarios/paper_jsbsim.yaml
modes: [nmpcf-m]
seeds: {start: 0, stop: 100}
noise:
  - {name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1, rates: estimated}
variants:
  - {name: J3Cub, set: {truth.model: jsbsim}}
  - {name: "J3Cub, filter", set: {truth.model: jsbsim, controller.safety_filter: true}}
  - {name: "J3Cub, filter, others as Cubs", set: {truth.model: jsbsim, controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84}}
  - {name: "J3Cub, filter, others as Cubs, 3 s backups", set: {truth.model: jsbsim, controller.safety_filter: true, controller.safety_other_accel_max_mps2: 9.84, controller.safety_horizon_s: 3.0}}
