"""Measured EHA runs as the model sees them (the input adapter of ``sims diagnose``, declared in diagnosis.py):
the reference as a Profile, offsets and run conditions from the data.

The files are used as recorded (``../shared/data/eha/*.csv``, measured-data format): nothing is
hand-edited. What the reader estimates, and how:

* pressure offsets: before the first move the rod is at rest and unloaded, both lines open to the
  accumulator (the pilot-operated check valves are both open at p1 = p2). The mean p1 over that
  window is taken as the accumulator pressure (p1 offset 0: its calibration has a proper zero,
  0.0625 x ADC - 0.625 bar) and the p2 offset is mean p2 - mean p1 over the same window (the p2
  channel's -18.333 bar intercept is off by -0.2 to -1.0 bar in the shared runs);
* the load level of the run (the second circuit's pressure setting is not logged): the median
  piston force p1 A1 - p2 A2 on the steady part of the extension ramps, and p2 A2 - p1 A1 on the
  retraction ramps, less the model's viscous friction at the median ramp speed and less the rod force
  of any discovery term of the parameter set being simulated (``rod_force_terms``, see
  ``run_conditions``): the load is what the rod's force balance leaves on a steady ramp, so a term the
  model is given is not also counted in the load;
* the controller's gain, direction ratio and saturation, by least squares of motor_cmd on the
  logged error reference - position (``controller_from_data``).

The reference is the controller's digital set point (0.025 mm counts): it drives the model exactly,
sample for sample, as a piecewise-linear command profile (command_ma = 4 + 16 reference / stroke).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...diagnose.data import command_input_profile
from ...parameters import InputError
from ...profiles import Profile
from ...traces import read_trace
from .rhs import TABLE

STROKE_M = TABLE.by_name["stroke_m"].default
AREA_A = TABLE.by_name["piston_area_a_m2"].default
AREA_B = TABLE.by_name["piston_area_b_m2"].default
REST_MARGIN_S = 0.2      # the rest window ends this long before the reference first moves
MIN_REST_S = 0.5
STEADY_AFTER_S = 0.5     # ramp samples this long after a move starts count as steady
RAMP_SPEED_M_S = 5e-3    # |d reference / dt| above this is a ramp
RATE_WINDOW_S = 0.02     # the reference rate is averaged over this window


def reference_profile(name: str, time_s: np.ndarray, reference_m: np.ndarray) -> Profile:
    """A position reference as the model's command profile, sample for sample (command_ma = 4 + 16 reference / stroke)."""
    return command_input_profile(name, np.array(time_s, dtype=float), 4.0 + 16.0 * np.clip(reference_m / STROKE_M, 0.0, 1.0),
                                 float(time_s[-1]))


@dataclass
class Run:
    name: str
    time_s: np.ndarray
    reference_m: np.ndarray
    position_m: np.ndarray
    p1_pa: np.ndarray
    p2_pa: np.ndarray
    motor_cmd: np.ndarray
    rest: np.ndarray            # mask of the unloaded rest window before the first move
    p1_offset_pa: float
    p2_offset_pa: float
    accumulator_pa: float
    path: str = ""              # the file it was read from

    @property
    def key(self) -> str:
        """What the diagnosis calls the run (fit / held-out part labels): the file's stem."""
        return self.name

    def profile(self) -> Profile:
        return reference_profile(self.name, self.time_s, self.reference_m)

    def reference_rate(self) -> np.ndarray:
        """d reference / dt [m/s], averaged over RATE_WINDOW_S: a set point in position counts steps every few samples."""
        rate = np.gradient(self.reference_m, self.time_s)
        n = max(int(round(RATE_WINDOW_S / float(np.median(np.diff(self.time_s))))), 1)
        return np.convolve(rate, np.ones(n) / n, mode="same")

    def ramps(self, sign: int) -> np.ndarray:
        """Mask of steady ramp samples in one direction (+1 extension, -1 retraction)."""
        moving = sign * self.reference_rate() > RAMP_SPEED_M_S
        starts = self.time_s[np.flatnonzero(np.diff(moving.astype(int)) == 1) + 1]
        steady = moving.copy()
        for t0 in starts:
            steady &= ~((self.time_s >= t0) & (self.time_s < t0 + STEADY_AFTER_S))
        return steady


def read_run(path: str | Path) -> Run:
    """Read one measured EHA run (measured-data format with reference_m, position_m, p1_pa, p2_pa)."""
    frame, _meta = read_trace(path, min_samples=1000, stroke_m=STROKE_M)
    for col in ("reference_m", "p1_pa", "p2_pa"):
        if col not in frame:
            raise InputError(f"{path}: missing column '{col}' (the eha model needs the reference and both chamber pressures)")
        if not np.all(np.isfinite(frame[col].to_numpy(float))):
            row = int(np.flatnonzero(~np.isfinite(frame[col].to_numpy(float)))[0]) + 2
            raise InputError(f"{path}: column '{col}', row {row}: NaN or inf")
    t = frame["time_s"].to_numpy(float)
    t = t - t[0]
    ref = frame["reference_m"].to_numpy(float)
    moved = np.flatnonzero(np.abs(ref - ref[0]) > 1e-5)
    t_move = t[moved[0]] if moved.size else t[-1]
    rest = t < t_move - REST_MARGIN_S
    if t[rest].size == 0 or t[rest][-1] < MIN_REST_S:
        raise InputError(f"{path}: column 'reference_m': fewer than {MIN_REST_S} s at rest before the first move "
                         "(needed to estimate the pressure offsets)")
    p1 = frame["p1_pa"].to_numpy(float)
    p2 = frame["p2_pa"].to_numpy(float)
    acc = float(np.mean(p1[rest]))
    cmd = frame["motor_cmd"].to_numpy(float) if "motor_cmd" in frame else np.full(t.size, np.nan)
    return Run(Path(path).stem, t, ref, frame["position_m"].to_numpy(float), p1, p2, cmd, rest,
               0.0, float(np.mean(p2[rest]) - acc), acc, str(path))


# The discovery extension rows of the rod force balance (rhs.py: m y'' = p1 A1 - p2 A2 - friction - load + stops
# + extra, extra + in extension) that run_conditions takes out of the load estimate.
ROD_FORCE_TERMS = ("ext_rod_force_sign_n", "ext_rod_force_sign_position_n", "ext_rod_force_velocity_squared_n_s2_m2",
                   "ext_rod_force_position_n", "ext_rod_force_pressure_m2", "ext_rod_force_position_squared_n",
                   "ext_rod_force_near_stop_n")


def extra_rod_force(run: Run, terms: dict, sign: int, speed_m_s: float, mask: np.ndarray,
                    stroke_m: float = TABLE.by_name["cylinder_stroke_m"].default,
                    stop_low_m: float = TABLE.by_name["stop_low_m"].default, coulomb_n: float = 0.0) -> np.ndarray:
    """The extension rows' extra rod force [N] (+ in extension) at the ramp samples ``mask`` of one direction,
    as rhs.py writes it, from the measured position and offset-corrected pressures:

        -sgn(v) (max(Fc - e, 0) - Fc) + theta_3 v|v| + theta_4 y/stroke + theta_5 (p1 - p2)
        + theta_6 (y/stroke)^2 + theta_7 (1 - d)^2,  d = (y - y_stop) / (0.1 stroke) clipped to [0, 1],
        e = theta_1 + theta_2 y/stroke

    The first term is the friction the two sgn(v) rows add to the rod's Coulomb level Fc (``coulomb_n``) inside
    the elasto-plastic law (sims.components.friction.discovered_friction_levels: the level stays >= 0), at
    steady sliding (a steady ramp samples the rod moving in the ramp's direction, sgn(v) = ``sign``, at 6x the
    Stribeck velocity: the level is Fc to within 3 % of Fs - Fc); v|v| = sign speed^2 at the ramp's median
    speed (as the viscous friction is taken).
    """
    y = run.position_m[mask]
    frac = y / stroke_m
    dp = (run.p1_pa[mask] - run.p1_offset_pa) - (run.p2_pa[mask] - run.p2_offset_pa)
    near = np.clip(1.0 - (y - stop_low_m) / (0.1 * stroke_m), 0.0, 1.0)
    t = {n: float(terms.get(n, 0.0)) for n in ROD_FORCE_TERMS}
    extra_level = np.maximum(coulomb_n - (t["ext_rod_force_sign_n"] + t["ext_rod_force_sign_position_n"] * frac), 0.0) - coulomb_n
    return (-sign * extra_level
            + t["ext_rod_force_velocity_squared_n_s2_m2"] * sign * speed_m_s ** 2
            + t["ext_rod_force_position_n"] * frac + t["ext_rod_force_pressure_m2"] * dp
            + t["ext_rod_force_position_squared_n"] * frac ** 2 + t["ext_rod_force_near_stop_n"] * near ** 2)


def run_conditions(run: Run, viscous_n_s_m: float, window: np.ndarray | None = None,
                   rod_force_terms: dict | None = None, stroke_m: float = TABLE.by_name["cylinder_stroke_m"].default,
                   stop_low_m: float = TABLE.by_name["stop_low_m"].default, coulomb_n: float = 0.0) -> dict:
    """Parameter overrides this run fixes: offsets, accumulator pressure and load level (see module docstring).

    ``window``: mask of the samples the load level may be estimated from (default: the whole run).
    ``rod_force_terms``: the discovery extension rows of the parameter set the conditions are for
    (``ROD_FORCE_TERMS`` -> coefficient, SI). On a steady ramp the rod's force balance (rhs.py, inertia
    neglected) is 0 = F_p - c v - F_load + F_extra, so the load opposing the ramp's direction s (+1 extension,
    -1 retraction) is

        F_load,s = median(s (F_p + F_extra)) - c |v|  [N],  F_p = (p1 - o1) A1 - (p2 - o2) A2

    over the ramp's steady samples (c: viscous friction [N s/m], |v| the median ramp speed [m/s]; ``coulomb_n``:
    the rod's Coulomb level, which the sgn(v) terms raise or lower, ``extra_rod_force``). Without
    extension terms F_extra = 0 and this is the reader's estimate bit for bit; with them, a friction the
    term carries is not counted a second time in the load.
    """
    v = np.gradient(run.position_m, run.time_s)
    force = (run.p1_pa - run.p1_offset_pa) * AREA_A - (run.p2_pa - run.p2_offset_pa) * AREA_B
    out = {"sensor_p1_offset_pa": run.p1_offset_pa, "sensor_p2_offset_pa": run.p2_offset_pa,
           "accumulator_pressure_pa": run.accumulator_pa}
    terms = {n: c for n, c in (rod_force_terms or {}).items() if n in ROD_FORCE_TERMS and c != 0.0}
    for sign, name in ((1, "load_extend_force_n"), (-1, "load_retract_force_n")):
        m = run.ramps(sign) if window is None else run.ramps(sign) & window
        if m.sum() < 100:
            out[name] = TABLE.by_name[name].default
            continue
        speed = float(np.median(np.abs(v[m])))
        ramp_force = force[m]
        if terms:
            ramp_force = ramp_force + extra_rod_force(run, terms, sign, speed, m, stroke_m, stop_low_m, coulomb_n)
        out[name] = float(max(sign * np.median(ramp_force) - viscous_n_s_m * speed, 0.0))
    return out


def controller_from_data(runs: list[Run]) -> dict:
    """Controller gain [counts/m], retraction gain ratio and saturation [counts] from motor_cmd vs the logged error."""
    e = np.concatenate([r.reference_m - r.position_m for r in runs])
    u = np.concatenate([r.motor_cmd for r in runs])
    ok = np.isfinite(u)
    e, u = e[ok], u[ok]
    gains = []
    for sign in (1, -1):
        m = (sign * e > 3e-4) & (np.abs(u) < 1000.0)  # unsaturated, beyond the 0.025 mm quantisation
        gains.append(float(np.sum(e[m] * u[m]) / np.sum(e[m] ** 2)))
    big = np.abs(e) > 4.5e-3  # errors beyond the linear range: the saturated output
    sat = float(np.median(np.abs(u[big]))) if big.sum() > 50 else float(np.percentile(np.abs(u), 99.5))
    return {"controller_gain_cmd_m": gains[0], "controller_retract_gain_ratio": gains[1] / gains[0],
            "controller_saturation_cmd": sat}
