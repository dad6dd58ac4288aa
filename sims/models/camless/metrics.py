"""Online metrics of ``camless``: one row per variant, computed inside the kernel at every accepted step.

Each of a variant's eight lanes (one per actuator, rhs.py) accumulates its valve's metrics and the engine's
(hooks.extra_update: integrals weighted by the step, crossings on the step's cubic Hermite interpolant);
model.reduce_lanes makes the variant's row: the engine metrics from the lane of actuator 0, the valve
metrics as below over the active valves.

Over the measured cycles (after the profile's warm-up cycles), over the valves of the active cylinders:

- achieved_lift_m: the smallest peak lift of any activation window (switch-open to the next switch-open;
  the last window counts once its close command has come). NaN if no window was measured.
- opening_angle_error_deg / closing_angle_error_deg: crank angle [deg] at which the lift crossed
  ``event_lift_m`` (upward / downward, interpolated within the step) minus the target angle of the
  parameter table; the signed error of largest magnitude over all valves and events. +inf if a window
  had no opening (closing) at all.
- seating_velocity_m_s: the largest speed at which a valve reached its seat (lift crossing 0).
- valve_piston_interference_m: max over time of (lift - piston distance below TDC - clearance);
  > 0 means the valve head hits the piston, negative values are the smallest margin.
- engine_speed_mean_rpm: mean crankshaft speed; engine_speed_ripple_rpm: the largest max - min speed
  within one engine cycle (720 degrees).
- position_alarm_time_s: first time a valve's measured lift (valve-position sensor) disagrees with its
  command by more than ``position_alarm_band`` x stroke (open: below full lift minus the band; closed:
  above the band) for ``position_alarm_delay_s`` (lift-plausibility monitor); inf = never.
- pressure_alarm_time_s: first time a valve commanded closed has its closing-chamber pressure more than
  ``pressure_alarm_band_pa`` from the supply for ``pressure_alarm_delay_s`` (hold-pressure monitor, sees
  piston leakage); inf = never.
- tracking_exceed_time_s: always NaN (the camless valves have no position demand to track); carried so
  that every model's results have the columns the FMEA report reads.
"""
from __future__ import annotations

import numpy as np

from ...parameters import InputError

METRICS = (
    ("achieved_lift_m", "m", "smallest peak valve lift of any measured activation window"),
    ("opening_angle_error_deg", "deg", "opening event (lift crossing event_lift_m) minus target angle, worst signed"),
    ("closing_angle_error_deg", "deg", "closing event minus target angle, worst signed"),
    ("seating_velocity_m_s", "m/s", "largest valve speed at seat contact"),
    ("valve_piston_interference_m", "m", "max of lift - piston drop from TDC - clearance (> 0: contact)"),
    ("engine_speed_mean_rpm", "rpm", "mean crankshaft speed over the measured cycles"),
    ("engine_speed_ripple_rpm", "rpm", "largest max - min crankshaft speed within one engine cycle"),
    ("position_alarm_time_s", "s", "first lift-plausibility alarm (inf = none)"),
    ("pressure_alarm_time_s", "s", "first hold-pressure alarm (inf = none)"),
    ("tracking_exceed_time_s", "s", "not defined for camless (NaN)"),
)
METRIC_NAMES = tuple(m[0] for m in METRICS)
N_METRICS = len(METRICS)

SETTINGS = (
    ("event_lift_m", 1.0e-3), ("metrics_start_s", 0.0),
    ("position_alarm_band", 0.1), ("position_alarm_delay_s", 0.005),
    ("pressure_alarm_band_pa", 10.0e6), ("pressure_alarm_delay_s", 0.005),
    ("exceed_threshold", 0.0),
)
SETTING_NAMES = tuple(s[0] for s in SETTINGS)
S_EVENT_LIFT, S_START, S_POS_BAND, S_POS_DELAY, S_PRS_BAND, S_PRS_DELAY, S_EXCEED = range(len(SETTINGS))


def metric_settings(profile, overrides: dict | None = None, where: str = "metrics") -> np.ndarray:
    """Settings vector for a profile: measurement starts after its warm-up cycles."""
    values = dict(SETTINGS)
    values["metrics_start_s"] = profile.metrics_start_s
    for k, v in (overrides or {}).items():
        if k not in values:
            raise InputError(f"{where}.{k}: unknown metric setting (valid: {', '.join(SETTING_NAMES)})")
        values[k] = float(v)
    return np.array([values[name] for name in SETTING_NAMES], dtype=np.float64)


def metric_applicable(metric: str, profile) -> str | None:
    if metric == "tracking_exceed_time_s":
        return "camless valves have no position demand"
    return None
