# Nominal-tolerance study: no faults, manufacturing and oil-condition tolerances only, Sobol' sampling.
# Question: does a healthy actuator within its tolerance band meet the step-response requirements?
name: nominal_tolerances
description: step response of healthy LP actuators across manufacturing and oil tolerances
model: st_lp
profile: {name: step, settings: {start: 0.2, end: 0.6}}
samples: 8192
seed: 7
sampling: sobol
chunk_size: 2048
tolerances:
  supply_pressure_pa: {dist: truncnormal, sd: 0.04, low: -0.1, high: 0.1, relative: true}
  entrained_air_fraction: {dist: lognormal, sigma: 0.3, relative: true}
  spool_spring_rate_n_m: {dist: normal, sd: 0.03, relative: true}
  spool_port_width_m: {dist: uniform, low: -0.1, high: 0.1, relative: true}
  ih_time_constant_s: {dist: triangular, low: -0.3, mode: 0.0, high: 0.5, relative: true}
  friction_coulomb_rod_n: {dist: uniform, low: 75, high: 300}
  closing_spring_preload_n: {dist: normal, sd: 0.05, relative: true}
  guide_mass_kg: {dist: uniform, low: -0.1, high: 0.1, relative: true}
  cylinder_damping_n_s_m: {dist: uniform, low: -0.5, high: 0.5, relative: true}
criteria:
  - {name: slow_rise, metric: rise_time_s, op: ">", threshold: 0.35, effect: "slow response to load demand", severity: 5}
  - {name: slow_settling, metric: settling_time_s, op: ">", threshold: 0.8, effect: "slow settling after a load step", severity: 4}
  - {name: overshoot, metric: overshoot_pct, op: ">", threshold: 5.0, effect: "overshoot of steam flow after a step", severity: 5}
  - {name: offset, metric: steady_state_error_m, abs: true, op: ">", threshold: 0.5 % stroke, effect: "steady position offset", severity: 3}
