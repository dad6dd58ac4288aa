"""Test profiles of a turbine plant (a model whose actuator runs in closed loop under its governor).

The block loop hands every model the same three piecewise-linear channels; for a plant they mean:

- command channel: the generator's electrical load L [per unit of rating] (not an actuator command: the
  governor makes that);
- supply channel: the actuator's oil supply factor (1 nominal);
- dump channel: the emergency stop valve's test demand, the fraction of its travel a partial-stroke test
  closes (0 = open; the trip closes it whatever this says).

Profiles:

- ``load_rejection``: steady at ``load``, then the breaker opens at ``settle_s``: the load steps to ``to``
  (0 = full rejection, e.g. 0.5 = partial; a ``to`` above ``load`` is a load step up);
- ``governor_hold``: constant load for ``seconds``; the swing metrics watch the settled window after
  ``settle_s`` (hunting shows there);
- ``partial_stroke_test``: the ESV is stroked to 1 - ``travel`` and back at constant load.

``PlantProfile.event_time_s`` marks the load change (the metrics' energy let through starts there) and
``window_start_s`` the settled window.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass

import numpy as np

from ..parameters import InputError
from . import MAX_PROFILE_S, Profile

DEFINITIONS = {
    "load_rejection": {"description": "generator breaker opens: electrical load steps from load to `to` (0 full, 0.5 partial)",
                       "settings": {"load": 1.0, "to": 0.0, "settle_s": 3.0, "after_s": 7.0}},
    "governor_hold": {"description": "speed control at constant load; load and speed swings (hunting) after settle_s",
                      "settings": {"load": 0.7, "settle_s": 5.0, "seconds": 25.0}},
    "partial_stroke_test": {"description": "emergency stop valve stroked to 1 - travel and back at constant load",
                            "settings": {"load": 0.8, "settle_s": 2.0, "travel": 0.2, "stroke_s": 1.0, "hold_s": 2.0,
                                         "after_s": 5.0}},
}
PROFILE_NAMES = tuple(DEFINITIONS)
RANGES = {"load": (0.0, 1.5), "to": (0.0, 1.5), "travel": (0.0, 0.9)}  # per unit load; ESV travel fraction


@dataclass
class PlantProfile(Profile):
    event_time_s: float = -1.0    # the load change [s], -1: none
    window_start_s: float = 0.0   # start of the settled window of the swing metrics [s]


def _settings(name: str, given: dict | None, where: str) -> dict:
    merged = dict(DEFINITIONS[name]["settings"])
    for key, value in (given or {}).items():
        if key not in merged:
            close = difflib.get_close_matches(key, list(merged), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(merged)})"
            raise InputError(f"{where}.settings.{key}: unknown setting of profile {name}{hint}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise InputError(f"{where}.settings.{key}: must be a finite number, got {value!r}")
        merged[key] = float(value)
    for key, value in merged.items():
        low, high = RANGES.get(key, (0.0, MAX_PROFILE_S))
        if not (low <= value <= high) or (key.endswith("_s") and key != "settle_s" and value <= 0.0):
            raise InputError(f"{where}.settings.{key}: {value:g} outside [{low:g}, {high:g}]")
    return merged


def build_profile(name: str, settings: dict | None = None, duration_s: float | None = None,
                  where: str = "profile") -> PlantProfile:
    """A plant profile by name, with setting overrides and an optional total duration (extends the end)."""
    if name not in DEFINITIONS:
        close = difflib.get_close_matches(name, PROFILE_NAMES, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(PROFILE_NAMES)})"
        raise InputError(f"{where}: unknown profile '{name}'{hint}")
    s = _settings(name, settings, where)
    event, window = -1.0, 0.0
    load_t, load_v = [0.0], [s["load"]]
    esv_t, esv_v = [0.0], [0.0]
    if name == "load_rejection":
        event = s["settle_s"]
        natural = s["settle_s"] + s["after_s"]
        load_t += [event, event]
        load_v += [s["load"], s["to"]]
        window = event + 0.5 * s["after_s"]
    elif name == "governor_hold":
        natural = s["seconds"]
        window = min(s["settle_s"], natural)
    else:  # partial_stroke_test
        t1 = s["settle_s"] + s["stroke_s"]
        t2 = t1 + s["hold_s"]
        natural = t2 + s["stroke_s"] + s["after_s"]
        esv_t += [s["settle_s"], t1, t2, t2 + s["stroke_s"]]
        esv_v += [0.0, s["travel"], s["travel"], 0.0]
        window = s["settle_s"]
    total = natural if duration_s is None else float(duration_s)
    if not (0.0 < total <= MAX_PROFILE_S):
        raise InputError(f"{where}: duration must be in (0, {MAX_PROFILE_S:g}] s, got {total:g}")

    def channel(times, values):
        times, values = list(times), list(values)
        keep = [k for k, t in enumerate(times) if t <= total]
        times, values = [times[k] for k in keep], [values[k] for k in keep]
        times.append(max(total, times[-1]))
        values.append(values[-1])
        return np.array(times, dtype=np.float64), np.array(values, dtype=np.float64)

    ct, cv = channel(load_t, load_v)
    st, sv = channel([0.0], [1.0])
    dt_, dv = channel(esv_t, esv_v)
    return PlantProfile(name=name, settings=s, duration_s=total, command_times=ct, command_ma=cv,
                        supply_times=st, supply_factor=sv, dump_times=dt_, dump_open=dv,
                        hold_intervals=[(min(window, total), total)], event_time_s=event if event < total else -1.0,
                        window_start_s=window)
