# Fault sweep of the EHA bench (ivliev123/Electro-Hydraulic-Actuator), with the model as calibrated on the
# measured runs eha_1_4 + eha_5_2 by `python -m sims.validation.eha_calibration` (sims/models/eha/calibrated.json,
# diagnosis "eha_1_4+eha_5_2": baseline + load_circuit_leakage, held-out RMSE 0.261 mm on eha_3_3; re-calibrated
# 2026-12-24 under error control, with the elasto-plastic rod friction, from five starts).
name: eha_bench_faults
description: >
  electro-hydrostatic actuator bench at the medium load (6 kN opposing extension, 2 kN retraction),
  consecutive ramps over half of the 75 mm stroke: rod friction from contaminated oil, piston-seal and
  pump leakage and position-sensor drift at random severities, with tolerances on the calibrated
  parameters
model: eha
parameters:
  controller_gain_cmd_m: 366100.0
  controller_retract_gain_ratio: 0.7588
  controller_saturation_cmd: 1256.0
  motor_speed_per_cmd_rad_s: 0.1074
  motor_time_constant_s: 0.1731
  motor_droop_rad_s_pa: 5.808e-09
  pump_internal_leakage_m3_s_pa: 1.469e-12
  viscous_friction_n_s_m: 162100.0
  load_stiffness_n_m: 5397000.0
  bulk_modulus_pa: 203600000.0
  makeup_conductance_m3_s_pa: 2.662e-11
  load_leakage_flow_gain: 7.625e-11
  load_extend_force_n: 6000.0
  load_retract_force_n: 2000.0
  accumulator_pressure_pa: 4.85e+5
profile: {name: consecutive_ramps, settings: {low: 0.1, high: 0.6, mid: 0.4, ramp_s: 4.0}}   # ramps of 5-11 mm/s (the bench ran 12.5; its saturated speed is about 17)
samples: 128
seed: 9
sampling: random
chunk_size: 64
tolerances:
  motor_speed_per_cmd_rad_s: {dist: normal, sd: 0.03, relative: true}
  bulk_modulus_pa: {dist: truncnormal, sd: 0.1, low: -0.3, high: 0.3, relative: true}
  load_extend_force_n: {dist: uniform, low: -0.1, high: 0.1, relative: true}
faults:
  contamination_friction: {probability: 0.4, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 2.0e-5}
  leakage: {probability: 0.4, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 1.0e-5}
  decalibration: {probability: 0.3, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 5.0e-6}
criteria:
  - {name: tracking, metric: tracking_error_max_m, op: ">", threshold: 8 % stroke, effect: "rod lags the position demand by twice the loop's design lag (3 mm measured at 12.5 mm/s)", severity: 6}
  - {name: offset, metric: steady_state_error_m, abs: true, op: ">", threshold: 1 % stroke, effect: "steady position offset at hold", severity: 4}
  - {name: hunting, metric: limit_cycle_reversals, op: ">", threshold: 6, effect: "limit cycle at hold", severity: 5}
monitors:
  position_deviation: {band: 10 % stroke, delay_s: 0.5}
fmea:
  item: electro-hydrostatic position actuator (eha bench)
  function: follow the position demand within its design lag and hold position under load
  mission_time_h: 2000
