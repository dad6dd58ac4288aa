# A test programme: every variant runs three tests with the same draws (tolerances, faults, onsets).
# One profile exercises only some fault families: spring loss hardly shows on the consecutive ramps
# (the spring only matters when the oil force goes), it does on the trip test.
name: programme_demo
description: >
  LP actuator (st_lp) with all its fault families, each variant tested on the consecutive ramps (tracking),
  a command step (response) and a trip from 80 % open (fail-safe closure)
model: st_lp
tests:
  - name: ramps
    profile: consecutive_ramps
    monitors:
      position_deviation: {band: 5.5 % stroke, delay_s: 0.3}
      pressure_band: {band_pa: 15000, delay_s: 0.2}
  - name: step
    profile: {name: step, settings: {start: 0.2, end: 0.6, settle_s: 1.0, after_s: 3.0}}
    monitors:
      position_deviation: {band: 5.5 % stroke, delay_s: 0.3}
  - name: trip
    profile: {name: trip, settings: {level: 0.8, settle_s: 1.0, dump_s: 0.05, after_s: 1.5}}
samples: 240
seed: 5
sampling: random
chunk_size: 80
tolerances:
  supply_pressure_pa: {dist: normal, sd: 0.03, relative: true}
  friction_coulomb_rod_n: {dist: uniform, low: -0.3, high: 0.3, relative: true}
  closing_spring_preload_n: {dist: normal, sd: 0.05, relative: true}
faults:
  contamination_friction: {probability: 0.15, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 2.0e-5}
  spool_sticking: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 5.0e-6}
  spring_loss: {probability: 0.15, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 1.0e-6}
  leakage: {probability: 0.15, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 1.0e-5}
  decalibration: {probability: 0.15, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 3.0e-5}
  trip_dump_failure: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 1.0e-6}
  ih_nozzle_fouling: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 1.0e-5}
  air_entrainment: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start, occurrence_per_hour: 1.0e-5}
criteria:
  - {name: tracking, test: ramps, metric: tracking_error_max_m, op: ">", threshold: 6 % stroke, effect: "valve position deviates from demand (steam-flow control error)", severity: 6}
  - {name: offset, test: ramps, metric: steady_state_error_m, abs: true, op: ">", threshold: 2 % stroke, effect: "steady position offset (miscalibrated steam flow)", severity: 4}
  - {name: slow_step, test: step, metric: settling_time_s, op: ">", threshold: 1.5, effect: "slow response to a load change (speed deviation)", severity: 5}
  - {name: slow_trip, test: trip, metric: trip_closure_time_s, op: ">", threshold: 0.3, effect: "fail-safe closure too slow (overspeed on load rejection)", severity: 10}
fmea:
  item: steam-turbine control valve LP oil actuator (st_lp)
  function: position the control valve to the 4-20 mA demand; close on trip
  mission_time_h: 8760
