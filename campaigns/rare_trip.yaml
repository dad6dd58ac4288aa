# Rare-event campaign: the probability that the valve is not closed (above 5 % of stroke) 0.3 s after
# a trip from 80 % open, by subset simulation over tolerances and two rare faults (about 1e-3;
# benchmarks/rare_campaign.py compares it with crude Monte Carlo on the same inputs). The criterion
# judges the position at the end of the test, a continuous margin, rather than trip_closure_time_s,
# which comes in steps of dt (docs/rare.md).
name: rare_trip
description: valve still open 0.3 s after a trip from 80 % open, under tolerances, spring loss and contamination
model: st_lp
profile: {name: trip, settings: {level: 0.8, settle_s: 0.3, dump_s: 0.05, after_s: 0.3}}
seed: 3
sampling: {method: subset, criterion: slow_trip, target_cov: 0.25, max_variants: 160000, samples_per_level: 500}
tolerances:
  closing_spring_preload_n: {dist: normal, sd: 0.05, relative: true}
  friction_coulomb_rod_n: {dist: lognormal, sigma: 0.3, relative: true}
  guide_mass_kg: {dist: normal, sd: 0.05, relative: true}
  trip_dump_area_m2: {dist: normal, sd: 0.1, relative: true}
  entrained_air_fraction: {dist: lognormal, sigma: 0.3, relative: true}
faults:
  spring_loss: {probability: 0.002, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start}
  contamination_friction: {probability: 0.002, severity: {dist: uniform, low: 0.0, high: 1.0}, onset: at_start}
criteria:
  - {name: slow_trip, metric: final_position_m, op: ">", threshold: 5 % stroke, effect: "fail-safe closure too slow (overspeed on load rejection)", severity: 10}
