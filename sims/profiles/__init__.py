"""Test profiles (step, consecutive ramps, hold, sine, de-energisation, trip) built from data.

A profile becomes three piecewise-linear channels in time (command in mA,
supply factor, dump-valve opening) plus markers (step time, trip time) and a
hold mask, all sampled on the integrator's time grid. The reference solver
evaluates the same breakpoints exactly (``channel_value``).
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ..components._jit import jit
from ..parameters import InputError

_DEFINITIONS = yaml.safe_load((Path(__file__).parent / "profiles.yaml").read_text())
PROFILE_NAMES = tuple(_DEFINITIONS)
SINE_POINTS_PER_CYCLE = 64


def frac_to_ma(frac: float) -> float:
    return 4.0 + 16.0 * frac


@dataclass
class Profile:
    name: str
    settings: dict
    duration_s: float
    command_times: np.ndarray
    command_ma: np.ndarray
    supply_times: np.ndarray
    supply_factor: np.ndarray
    dump_times: np.ndarray
    dump_open: np.ndarray
    step_time_s: float = -1.0
    step_from_frac: float = 0.0
    step_to_frac: float = 0.0
    trip_time_s: float = -1.0
    hold_intervals: list = field(default_factory=list)
    max_dt_s: float | None = None  # largest step meeting 0.1 % of stroke on this profile (profiles.yaml)

    def default_dt(self, model_dt_s: float) -> float:
        return min(model_dt_s, self.max_dt_s) if self.max_dt_s else model_dt_s

    def breakpoints(self) -> np.ndarray:
        t = np.unique(np.concatenate([self.command_times, self.supply_times, self.dump_times]))
        return t[(t > 0) & (t < self.duration_s)]


@jit
def channel_value(times, values, t):
    """Piecewise-linear channel at time t; at a repeated time (a jump) the later value holds."""
    n = times.size
    if t <= times[0]:
        return values[0]
    if t >= times[n - 1]:
        return values[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:  # last index with times[lo] <= t
        mid = (lo + hi) // 2
        if times[mid] <= t:
            lo = mid
        else:
            hi = mid
    t0 = times[lo]
    t1 = times[hi]
    if t1 <= t0:
        return values[hi]
    return values[lo] + (values[hi] - values[lo]) * (t - t0) / (t1 - t0)


@jit
def channel_values(times, values, t_array):
    """channel_value at every time of t_array."""
    out = np.empty(t_array.size)
    for i in range(t_array.size):
        out[i] = channel_value(times, values, t_array[i])
    return out


MAX_PROFILE_S = 3600.0      # the longest test a profile may describe
MAX_SINE_POINTS = 1_000_000  # breakpoints of a sine segment (cycles x SINE_POINTS_PER_CYCLE)
# What each segment field may be: (low, high, low exclusive). Command fractions are 0 (4 mA) ... 1 (20 mA).
FIELD_RANGES = {
    "start": (0.0, 1.0, False), "hold": (0.0, MAX_PROFILE_S, False), "ramp.to": (0.0, 1.0, False),
    "ramp.seconds": (0.0, MAX_PROFILE_S, True), "step": (0.0, 1.0, False), "sine.amplitude": (0.0, 0.5, False),
    "sine.frequency_hz": (0.0, 1000.0, True), "sine.cycles": (0.0, 1e5, True), "supply.to": (0.0, 1.0, False),
    "supply.seconds": (0.0, MAX_PROFILE_S, False), "trip.seconds": (0.0, MAX_PROFILE_S, False),
}


def _resolve(value, settings: dict, where: str, field: str | None = None, setting_where: str | None = None):
    """A segment field's number: a literal or ``$setting``; range-checked against ``FIELD_RANGES[field]``.

    An error names the setting (``profile.settings.ramp_s``) when the value came from one."""
    name = where
    if isinstance(value, str) and value.startswith("$"):
        key = value[1:]
        if key not in settings:
            raise InputError(f"{where}: unknown profile setting '{key}'")
        value = settings[key]
        name = f"{setting_where}.settings.{key}" if setting_where else where
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{name}: must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{name}: must be finite, got {value!r}")
    if field in FIELD_RANGES:
        low, high, open_low = FIELD_RANGES[field]
        what = {"start": "a command fraction (0 = 4 mA, 1 = 20 mA)", "ramp.to": "a command fraction (0 = 4 mA, 1 = 20 mA)",
                "step": "a command fraction (0 = 4 mA, 1 = 20 mA)", "supply.to": "a supply factor (1 nominal, 0 dumped)"}
        if (open_low and v <= low) or v < low or v > high:
            rng = f"{'(' if open_low else '['}{low:g}, {high:g}]"
            raise InputError(f"{name}: {v:g} outside {rng}{' for ' + what[field] if field in what else ''}")
    return v


def build_profile(name: str, settings: dict | None = None, duration_s: float | None = None,
                  hold_settle_s: float = 0.5, where: str = "profile") -> Profile:
    """Build a named profile, with optional setting overrides and total duration (extends the last hold)."""
    if name not in _DEFINITIONS:
        close = difflib.get_close_matches(name, PROFILE_NAMES, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(PROFILE_NAMES)})"
        raise InputError(f"{where}: unknown profile '{name}'{hint}")
    spec = _DEFINITIONS[name]
    merged = dict(spec.get("settings", {}))
    for key, v in (settings or {}).items():
        if key not in merged:
            close = difflib.get_close_matches(key, list(merged), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise InputError(f"{where}.settings.{key}: unknown setting of profile {name}{hint}")
        merged[key] = v
    raw = dict(merged)
    for key in merged:
        if not (isinstance(raw[key], str) and raw[key].startswith("$")):
            merged[key] = _resolve(raw[key], raw, f"{where}.settings.{key}")
    for key in merged:
        merged[key] = _resolve(merged[key], merged, f"{where}.settings.{key}")
    start = _resolve(spec.get("start", merged.get("start", 0.0)), merged, f"{where}.start", "start", where)
    t = 0.0
    frac = start
    cmd = [(0.0, frac)]
    sup = [(0.0, 1.0)]
    dmp = [(0.0, 0.0)]
    supply_now = 1.0
    prof = dict(step_time_s=-1.0, step_from_frac=0.0, step_to_frac=0.0, trip_time_s=-1.0)
    holds = []
    for k, seg in enumerate(spec["segments"]):
        w = f"{where}.segments[{k}]"
        (kind, arg), = seg.items()
        if kind == "hold":
            dur = _resolve(arg, merged, w, "hold", where)
            if frac == cmd[-1][1]:
                holds.append((t + hold_settle_s, t + dur))
            t += dur
        elif kind == "ramp":
            to = _resolve(arg["to"], merged, w, "ramp.to", where)
            t += _resolve(arg["seconds"], merged, w, "ramp.seconds", where)
            frac = to
            cmd.append((t, frac))
        elif kind == "step":
            to = _resolve(arg, merged, w, "step", where)
            if prof["step_time_s"] < 0:
                prof.update(step_time_s=t, step_from_frac=frac, step_to_frac=to)
            cmd.append((t, frac))
            frac = to
            cmd.append((t, frac))
        elif kind == "sine":
            amp = _resolve(arg["amplitude"], merged, w, "sine.amplitude", where)
            f_hz = _resolve(arg["frequency_hz"], merged, w, "sine.frequency_hz", where)
            cycles = _resolve(arg["cycles"], merged, w, "sine.cycles", where)
            if not (0.0 <= frac - amp and frac + amp <= 1.0):
                raise InputError(f"{where}.settings.amplitude: a sine of {amp:g} about {frac:g} leaves the command range "
                                 "0 ... 1 (4 ... 20 mA)")
            if cycles / f_hz > MAX_PROFILE_S:
                raise InputError(f"{where}.settings.cycles: {cycles:g} cycles at {f_hz:g} Hz last {cycles / f_hz:g} s, "
                                 f"more than {MAX_PROFILE_S:g} s")
            n = int(round(cycles * SINE_POINTS_PER_CYCLE))
            if n > MAX_SINE_POINTS:
                raise InputError(f"{where}.settings.cycles: {cycles:g} cycles need {n:,} breakpoints (at most "
                                 f"{MAX_SINE_POINTS:,})")
            cmd.append((t, frac))
            for i in range(1, n + 1):
                tau = i / (SINE_POINTS_PER_CYCLE * f_hz)
                cmd.append((t + tau, frac + amp * math.sin(2 * math.pi * f_hz * tau)))
            t += cycles / f_hz
        elif kind == "supply":
            to = _resolve(arg["to"], merged, w, "supply.to", where)
            sup.append((t, supply_now))
            t_end = t + _resolve(arg["seconds"], merged, w, "supply.seconds", where)
            sup.append((t_end, to))
            supply_now = to
            cmd.append((t, frac))
            t = t_end
        elif kind == "trip":
            # The trip solenoid drops the command to 4 mA at once; the dump valve opens and the
            # supply header collapses over `seconds` (a real dump valve needs tens of ms to open).
            prof["trip_time_s"] = t
            cmd.append((t, frac))
            frac = 0.0
            cmd.append((t, frac))
            opening = _resolve(arg["seconds"], merged, w, "trip.seconds", where)
            sup.append((t, supply_now))
            sup.append((t + opening, 0.0))
            supply_now = 0.0
            dmp.append((t, 0.0))
            dmp.append((t + opening, 1.0))
        else:
            raise InputError(f"{w}: unknown segment kind '{kind}'")
        cmd.append((t, frac))
    natural = t
    if natural > MAX_PROFILE_S:
        raise InputError(f"{where}.settings: the profile lasts {natural:g} s with these settings, more than "
                         f"{MAX_PROFILE_S:g} s")
    total = natural if duration_s is None else float(duration_s)
    if not (0 < total <= MAX_PROFILE_S):
        raise InputError(f"{where}: duration must be in (0, {MAX_PROFILE_S:g}] s, got {total:g}")
    if total > natural and holds and holds[-1][1] == natural:
        holds[-1] = (holds[-1][0], total)
    for series, last in ((cmd, frac), (sup, supply_now), (dmp, dmp[-1][1])):
        series.append((max(total, series[-1][0]), last))

    def arr(series):
        a = np.array(series, dtype=np.float64)
        return a[:, 0].copy(), a[:, 1].copy()

    ct, cf = arr(cmd)
    st, sv = arr(sup)
    dt_, dv = arr(dmp)
    return Profile(name=name, settings=merged, duration_s=total, command_times=ct, command_ma=4.0 + 16.0 * cf,
                   supply_times=st, supply_factor=sv, dump_times=dt_, dump_open=dv, hold_intervals=holds,
                   max_dt_s=spec.get("max_dt_s"), **prof)
