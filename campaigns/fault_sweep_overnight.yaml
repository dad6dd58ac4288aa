# Overnight fault sweep: 200,000 actuators on the consecutive-ramps test, every fault family,
# single and multiple faults, with onsets at start, at a time, and as gradual drifts.
# Measured run time on a 2-core machine: see README ("Campaigns").
name: fault_sweep_overnight
description: all five fault families over their full severity range, with tolerances, on the consecutive-ramps test
model: st_lp
profile: consecutive_ramps
samples: 200000
seed: 2026
sampling: random
chunk_size: 8192
tolerances:
  supply_pressure_pa: {dist: normal, sd: 0.03, relative: true}
  entrained_air_fraction: {dist: lognormal, sigma: 0.3, relative: true}
  friction_coulomb_rod_n: {dist: uniform, low: -0.3, high: 0.3, relative: true}
  spool_port_width_m: {dist: uniform, low: -0.1, high: 0.1, relative: true}
  guide_mass_kg: {dist: triangular, low: -0.1, mode: 0.0, high: 0.1, relative: true}
  closing_spring_preload_n: {dist: normal, sd: 0.05, relative: true}
faults:
  contamination_friction:
    probability: 0.3
    severity: {dist: uniform, low: 0.0, high: 1.0}
    onset: at_start
    occurrence_per_hour: 2.0e-5
  spool_sticking:
    probability: 0.2
    severity: {dist: uniform, low: 0.0, high: 1.0}
    onset: {time_s: {dist: uniform, low: 1.0, high: 15.0}}
    occurrence_per_hour: 5.0e-6
  spring_loss:
    probability: 0.2
    severity: {dist: triangular, low: 0.0, mode: 0.2, high: 1.0}
    onset: at_start
    occurrence_per_hour: 1.0e-6
  leakage:
    probability: 0.25
    severity: {dist: uniform, low: 0.0, high: 1.0}
    onset: {drift: {start_s: 1.0, end_s: 15.0}}
    occurrence_per_hour: 1.0e-5
  decalibration:
    probability: 0.25
    severity: {dist: uniform, low: 0.0, high: 1.0}
    onset: at_start
    occurrence_per_hour: 3.0e-5
# Thresholds above the healthy population (issue 16): with the spool flow forces the healthy valve lags
# 4.8 % of stroke on the 10 mm/s ramps (p99 5.2 % with the tolerances), so tracking is judged at 6 % and the
# position-deviation monitor bands at 5.5 % (they were 4 % and 3.5 %: every healthy variant failed, README).
criteria:
  - {name: tracking, metric: tracking_error_max_m, op: ">", threshold: 6 % stroke, effect: "valve position deviates from demand (steam-flow control error)", severity: 6}
  - {name: hunting, metric: limit_cycle_reversals, op: ">", threshold: 3, effect: "limit cycle at hold (speed/load oscillation)", severity: 5}
  - {name: offset, metric: steady_state_error_m, abs: true, op: ">", threshold: 2 % stroke, effect: "steady position offset (miscalibrated steam flow)", severity: 4}
monitors:
  position_deviation: {band: 5.5 % stroke, delay_s: 0.3}
  pressure_band: {band_pa: 15000, delay_s: 0.2}
fmea:
  item: steam-turbine control valve LP oil actuator (st_lp)
  function: position the control valve to the 4-20 mA demand; close on trip
  mission_time_h: 8760
