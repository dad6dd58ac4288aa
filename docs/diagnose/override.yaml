# sims diagnose: st_lp calibrated on /work/wt-diag/docs/diagnose/field/test.csv; cause decalibration, held-out position RMSE gain 99.7 %
# include from a campaign: include: override.yaml
parameters:
  guide_mass_kg: 40.22638949925981
  cylinder_damping_n_s_m: 1892.4002906051455
  spool_port_width_m: 0.030495864003722176
  supply_pressure_pa: 786813.5110975684
  closing_spring_rate_n_m: 49431.01850432288
  ih_zero_offset_pa: -13733.3381753046
  ih_span_factor: 1.0642457543109316
  lvdt_offset_m: 0.0005937300327968978
