"""Engine operating points of ``camless`` (throttle, speed, load, cycles), built from profiles.yaml.

The camless model has no command signal: its input is the operating point,
and the valves are switched by the model's own crank angle. A profile is the
operating point plus the run length in engine cycles.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ...parameters import InputError

_DEFINITIONS = yaml.safe_load((Path(__file__).parent / "profiles.yaml").read_text())
PROFILE_NAMES = tuple(_DEFINITIONS)
SETTING_LIMITS = {  # allowed range of each setting
    "throttle": (0.0, 1.0), "speed_rpm": (300.0, 9000.0), "load_torque_per_cylinder_nm": (-200.0, 200.0),
    "cycles": (1, 200), "warmup_cycles": (0, 100), "start_deg": (-360.0, 360.0),
}
DURATION_MARGIN = 1.02  # run a little past the last nominal cycle end, so that its ripple is complete


@dataclass
class EngineProfile:
    name: str
    settings: dict
    duration_s: float
    throttle: float
    speed_rpm: float
    load_torque_per_cylinder_nm: float
    start_deg: float
    cycles: float
    warmup_cycles: float

    @property
    def cycle_time_s(self) -> float:
        """One four-stroke cycle (two revolutions) at the initial speed [s]."""
        return 120.0 / self.speed_rpm

    @property
    def metrics_start_s(self) -> float:
        return self.warmup_cycles * self.cycle_time_s

    def operating(self) -> np.ndarray:
        """(throttle, load per cylinder [N m], initial speed [rad/s], initial crank angle [rad]) for the kernel."""
        return np.array([self.throttle, self.load_torque_per_cylinder_nm, self.speed_rpm * np.pi / 30.0,
                         np.radians(self.start_deg)])

    def breakpoints(self) -> np.ndarray:
        return np.zeros(0)


def build_profile(name: str, settings: dict | None = None, duration_s: float | None = None,
                  where: str = "profile") -> EngineProfile:
    """A named operating point with optional setting overrides; ``duration_s`` overrides cycles x cycle time."""
    if name not in _DEFINITIONS:
        close = difflib.get_close_matches(str(name), PROFILE_NAMES, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(PROFILE_NAMES)})"
        raise InputError(f"{where}: unknown profile '{name}'{hint}")
    merged = dict(_DEFINITIONS[name]["settings"])
    for key, value in (settings or {}).items():
        if key not in merged:
            close = difflib.get_close_matches(str(key), list(merged), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f" (valid: {', '.join(merged)})"
            raise InputError(f"{where}.settings.{key}: unknown setting of profile {name}{hint}")
        merged[key] = value
    values = {}
    for key, value in merged.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where}.settings.{key}: must be a number, got {value!r}")
        v = float(value)
        low, high = SETTING_LIMITS[key]
        if not (low <= v <= high):
            raise InputError(f"{where}.settings.{key}: {v:g} outside [{low:g}, {high:g}]")
        values[key] = v
    if values["warmup_cycles"] >= values["cycles"]:
        raise InputError(f"{where}.settings.warmup_cycles: must be below cycles ({values['cycles']:g})")
    nominal = values["cycles"] * 120.0 / values["speed_rpm"] * DURATION_MARGIN
    duration = float(duration_s) if duration_s is not None else nominal
    if not 0 < duration <= 3600.0:
        raise InputError(f"{where}: duration must be in (0, 3600] s, got {duration:g}")
    return EngineProfile(name=name, settings=merged, duration_s=duration, throttle=values["throttle"],
                         speed_rpm=values["speed_rpm"], load_torque_per_cylinder_nm=values["load_torque_per_cylinder_nm"],
                         start_deg=values["start_deg"], cycles=values["cycles"], warmup_cycles=values["warmup_cycles"])
