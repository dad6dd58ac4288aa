# The FMEA programme (issue 17): every fault family of the turbine control valve's actuator and of its
# emergency stop valve, with tolerances, through five tests that together exercise every family:
#   - the actuator alone on the seed's bench tests (model st_lp inside st_turbine: the same draws, the
#     actuator's own rows): consecutive ramps (tracking, offset), a command step (response), a trip
#     from 80 % open (fail-safe closure, judged by steam flow);
#   - the actuator in its plant (model st_turbine: rotor, steam chest, droop + PI governor, overspeed trip,
#     ESV): a full load rejection (peak speed, trip demanded, destructive overspeed), governor hold at
#     70 % load (load swing, hunting in closed loop) and the emergency stop valve's partial-stroke test
#     (the only test that moves the ESV without a trip: its failure is otherwise latent).
# Every severity comes from what happens to the turbine (severity: consequence, the table
# fmea/tables/severity_turbine_consequence.csv). Sized to run in under 10 minutes on 2 cores (README).
name: fmea_programme
description: >
  8 MW steam turbine control valve: LP oil actuator (st_lp) on its bench tests and in closed loop with
  the turbine, governor, overspeed trip and emergency stop valve (st_turbine); all fault families
model: st_turbine
tests:
  - name: ramps
    model: st_lp
    profile: consecutive_ramps
    monitors:
      position_deviation: {band: 5.5 % stroke, delay_s: 0.3}
      pressure_band: {band_pa: 15000, delay_s: 0.2}
  - name: step
    model: st_lp
    profile: {name: step, settings: {start: 0.2, end: 0.6, settle_s: 1.0, after_s: 3.0}}
    # a 40 % step is a deviation by design: the alarm waits longer than the healthy settling (0.49-0.60 s)
    monitors:
      position_deviation: {band: 5.5 % stroke, delay_s: 1.0}
  - name: trip
    model: st_lp
    profile: {name: trip, settings: {level: 0.8, settle_s: 1.0, dump_s: 0.05, after_s: 1.5}}
  - name: load_rejection
    profile: {name: load_rejection, settings: {load: 1.0, to: 0.0, settle_s: 2.0, after_s: 6.0}}
  - name: governor_hold
    profile: {name: governor_hold, settings: {load: 0.7, settle_s: 4.0, seconds: 16.0}}
  - name: esv_stroke
    profile: {name: partial_stroke_test, settings: {load: 0.8, settle_s: 1.0, travel: 0.2, stroke_s: 1.0, hold_s: 1.0, after_s: 1.0}}
samples: 2000
seed: 17
sampling: random
chunk_size: 250
tolerances:
  supply_pressure_pa: {dist: normal, sd: 0.03, relative: true}
  entrained_air_fraction: {dist: lognormal, sigma: 0.3, relative: true}
  friction_coulomb_rod_n: {dist: uniform, low: -0.3, high: 0.3, relative: true}
  spool_port_width_m: {dist: uniform, low: -0.1, high: 0.1, relative: true}
  closing_spring_preload_n: {dist: normal, sd: 0.05, relative: true}
  inertia_constant_s: {dist: uniform, low: -0.1, high: 0.1, relative: true}
  steam_chest_time_constant_s: {dist: uniform, low: -0.2, high: 0.2, relative: true}
# Rates: assumed (no field data for this actuator); the error factor 10 says so (a lognormal band of
# lambda / 10 .. lambda x 10). Each family is present in 8-12 % of the variants: about 60 % of them carry
# no fault or one fault (the single-fault evidence the worksheet rates), the rest pairs (interactions).
faults:
  contamination_friction: {probability: 0.12, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
                           occurrence_per_hour: 2.0e-5, occurrence_error_factor: 10,
                           occurrence_source: "assumed: oil cleanliness excursions, order of OREDA valve-actuator rates"}
  spool_sticking: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
                   occurrence_per_hour: 5.0e-6, occurrence_error_factor: 10, occurrence_source: "assumed"}
  spring_loss: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
                occurrence_per_hour: 1.0e-6, occurrence_error_factor: 10, occurrence_source: "assumed: spring fatigue/corrosion"}
  leakage: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
            occurrence_per_hour: 1.0e-5, occurrence_error_factor: 10, occurrence_source: "assumed: seal wear"}
  decalibration: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
                  occurrence_per_hour: 3.0e-5, occurrence_error_factor: 10, occurrence_source: "assumed"}
  trip_dump_failure: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
                      occurrence_per_hour: 1.0e-6, occurrence_error_factor: 10, occurrence_source: "assumed"}
  ih_nozzle_fouling: {probability: 0.08, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
                      occurrence_per_hour: 1.0e-5, occurrence_error_factor: 10, occurrence_source: "assumed"}
  air_entrainment: {probability: 0.08, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
                    occurrence_per_hour: 1.0e-5, occurrence_error_factor: 10, occurrence_source: "assumed"}
  esv_failure: {probability: 0.1, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start,
                occurrence_per_hour: 2.0e-6, occurrence_error_factor: 10, occurrence_source: "assumed: stop-valve stem seizure"}
criteria:
  # the actuator's bench tests
  - {name: tracking, test: ramps, metric: tracking_error_max_m, op: ">", threshold: 6 % stroke, ftti_s: 1.0, reaction_s: 0.2,
     effect: "valve position deviates from demand (steam-flow control error)", severity: 6}
  - {name: offset, test: ramps, metric: steady_state_error_m, abs: true, op: ">", threshold: 2 % stroke,
     effect: "steady position offset (miscalibrated steam flow)", severity: consequence}
  - {name: slow_step, test: step, metric: settling_time_s, op: ">", threshold: 1.5,
     effect: "slow response to a load change (speed deviation)", severity: 5}
  # ftti_s 25: the trip test's trip comes 25 s into the programme (ramps 20 s + step 4 s + 1 s settle); a
  # slow closure is a latent failure, detected only if a monitor alarmed before the trip was demanded
  - {name: slow_trip, test: trip, metric: trip_flow_closure_time_s, op: ">", threshold: 0.3, ftti_s: 25.0,
     effect: "fail-safe closure too slow: a load rejection needs the emergency stop valve", severity: consequence}
  # the plant's tests
  - {name: trip_demanded, test: load_rejection, metric: overspeed_trip, op: ">", threshold: 0.5,
     effect: "overspeed trip and emergency stop valve demanded on a load rejection", severity: consequence}
  - {name: destructive_overspeed, test: load_rejection, metric: peak_speed_pct, op: ">", threshold: 120,
     effect: "rotor overspeed beyond its design limit (burst risk)", severity: consequence}
  - {name: load_swing, test: governor_hold, metric: load_swing_pct, op: ">", threshold: 2,
     effect: "load swings beyond the frequency-control band at hold", severity: consequence}
  # A healthy valve limit-cycles a little in closed loop (its rod's Coulomb friction against the PI's
  # integral: 11-15 reversals in the 12 s window, 0.7-0.9 % load swing): hunting is judged at twice that.
  - {name: hunting, test: governor_hold, metric: limit_cycle_reversals, op: ">", threshold: 30,
     effect: "valve hunting at hold in closed loop (stem and linkage fatigue)", severity: consequence}
  # S typed in: no consequence row; a lost protection layer is 'safe operation affected' (AIAG & VDA S 9)
  - {name: esv_stroke_failed, test: esv_stroke, metric: esv_travel_min, op: ">", threshold: 0.85,
     effect: "emergency stop valve does not stroke on its partial-stroke test: the overspeed protection's second barrier is lost (latent until a trip)",
     severity: 9}
fmea:
  item: steam-turbine control valve with LP oil actuator and emergency stop valve
  function: >-
    position the control valve to the governor's demand [tracking, offset, slow_step, load_swing, hunting];
    close the control valve on a trip [slow_trip];
    contain a full load rejection below the overspeed trip setting [trip_demanded, destructive_overspeed];
    close the emergency stop valve on an overspeed trip [esv_stroke_failed]
  exposure_time_h: 8760
  exposure: proof_test_interval
  # The FMEDA (IEC 61508-2 Annex C) of the actuator's fail-safe function: the control valve's trip closure as
  # a 1oo1 channel; the ESV in series is a second channel that this FMEDA does not combine (docs/fmea.md).
  # Repair times assumed: a shift to restore after an alarm, a day after a failed proof test.
  safety_function: {name: trip closure of the control valve (the actuator's fail-safe function), criteria: [slow_trip],
                    diagnostics: [position_deviation, pressure_band], proof_test_interval_h: 8760, mttr_h: 8, mrt_h: 24}
  team: actuator-fmea example
  revision: "1"
