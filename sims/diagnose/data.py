"""The reader of measured tests for command-driven models (a 4-20 mA command): the command as a model input,
the channels to match, their noise; and the Profile every diagnosis input is made into.

The command drives the model, so its acquisition noise would become an input
the model follows (at 0.004 mA, 0.025 % of span, that alone leaves about 0.4
LVDT noise sds of slow position error). We make the measured command a
piecewise-linear input in three steps: 5 ms block means (10 samples at
2 kHz); Ramer-Douglas-Peucker on the block means with a tolerance of 6 block
noise sds, which puts knots at the corners of ramps, holds and steps and
nowhere else; then a least-squares line through all raw samples of each knot interval
(one line per knot interval). Ramps and holds come out straight with the
noise averaged over whole segments; a step is spread over one 5 ms block, a
quarter of the I/H converter's 20 ms lag. Why it matters: 1 mA is 3.1 mm of
rod travel, so 0.001 mA of input error is 1.5 LVDT noise sds.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..parameters import InputError
from ..profiles import Profile
from ..traces import read_trace

COMMAND_BLOCK_S = 0.005
WARMUP_S = 0.3           # residuals before this are ignored: the model starts near, not at, equilibrium
HELDOUT_FRACTION = 0.4   # one file: the last 40 % of its time is held out
MIN_SAMPLES = 400        # 0.2 s at 2 kHz: fewer cannot carry a fit and a held-out part
# A channel whose resolution the sidecar does not declare is taken to be resolved to 12 bits of its full
# scale, the largest reading in the file (a gauge reads from zero): 195 Pa on an 8 bar pressure, 10 um on a
# 40 mm LVDT reading. Stated, not measured: a 12-bit acquisition is the coarse end of what rigs log.
DEFAULT_RESOLUTION_BITS = 12


def command_input_profile(name: str, command_times: np.ndarray, command_ma: np.ndarray, end_s: float) -> Profile:
    """A Profile driven by a command (piecewise linear between the given points), constant supply, dump closed.

    The one shape of every diagnosis input: a measured command, a measured position reference made into a
    command, or the synthetic test patterns.
    """
    return Profile(name=name, settings={}, duration_s=end_s, command_times=command_times, command_ma=command_ma,
                   supply_times=np.array([0.0, end_s]), supply_factor=np.ones(2),
                   dump_times=np.array([0.0, end_s]), dump_open=np.zeros(2))


def noise_sigma(x: np.ndarray) -> float:
    """Measurement-noise standard deviation from second differences (robust MAD; a ramp's second difference is 0).

    For white noise of sd s, the second difference has sd s sqrt(6). Quantisation
    adds q^2/12 to the variance and is counted in. Assumes the noise is white at
    the sampling rate (no anti-alias filter below Nyquist).
    """
    d2 = np.diff(x, 2)
    mad = np.median(np.abs(d2 - np.median(d2)))
    sigma = 1.4826 * mad / np.sqrt(6.0)
    if sigma <= 0:  # a quantised, nearly constant channel: fall back on the plain sd of the differences
        sigma = np.std(d2) / np.sqrt(6.0)
    return float(max(sigma, 1e-12))


def channel_resolution(path: str, meta: dict, column: str, values: np.ndarray) -> tuple[float, str]:
    """The smallest step channel ``column`` resolves [its unit], and where that comes from ("declared"/"default").

    Declared in the sidecar (``resolution: {column: step}``, measured-data format), else
    ``DEFAULT_RESOLUTION_BITS`` bits of the largest absolute reading.
    """
    declared = meta.get("resolution") or {}
    if not isinstance(declared, dict):
        raise InputError(f"{path}.meta.yaml: resolution: must be a mapping of column: step, got {type(declared).__name__}")
    if column in declared:
        step = declared[column]
        if isinstance(step, bool) or not isinstance(step, (int, float)) or not np.isfinite(step) or step <= 0:
            raise InputError(f"{path}.meta.yaml: resolution.{column}: must be a positive number, got {step!r}")
        return float(step), "declared"
    full_scale = float(np.max(np.abs(values))) if values.size else 0.0
    return full_scale / 2.0 ** DEFAULT_RESOLUTION_BITS, "default"


def floored_noise_sigma(values: np.ndarray, resolution: float) -> float:
    """The channel's noise sd: the second-difference estimate (``noise_sigma``), at least the quantisation
    noise of its resolution, q / sqrt(12).

    Without the floor an exact (digitally logged) channel had a noise estimate of 1e-6 of its unit, so a
    15 Pa model mismatch on 8 bar counted as 25,000 noise sds and every diagnosis said `unexplained`;
    and a coarsely quantised channel, whose second differences are mostly 0, came out far below its step.
    """
    return max(noise_sigma(values), resolution / np.sqrt(12.0))


def _rdp(t: np.ndarray, y: np.ndarray, tol: float) -> np.ndarray:
    """Indices kept by Ramer-Douglas-Peucker (vertical distance) on the polyline (t, y)."""
    keep = np.zeros(t.size, bool)
    keep[[0, -1]] = True
    stack = [(0, t.size - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        line = y[i] + (y[j] - y[i]) * (t[i + 1:j] - t[i]) / (t[j] - t[i])
        dev = np.abs(y[i + 1:j] - line)
        k = int(np.argmax(dev))
        if dev[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return np.flatnonzero(keep)


def _segment_lines(t: np.ndarray, y: np.ndarray, knots: np.ndarray, step_s: float, step_ma: float) -> tuple[np.ndarray, np.ndarray]:
    """A least-squares line through the raw samples of each knot interval; (times, values) with each knot twice.

    Segments are fitted independently: a continuous spline would let the samples
    of a step (which no line fits) pull the values of the holds either side.
    The jumps left at ramp corners are at the averaged noise level. A step (an
    interval shorter than ``step_s`` changing by more than ``step_ma``) keeps
    its raw samples, each held from its own time on: a line through a step
    would move its time by up to half a block.
    """
    times, values = [], []
    for k in range(knots.size - 1):
        lo, hi = knots[k], knots[k + 1]
        sel = (t >= lo) & (t <= hi)
        if hi - lo <= step_s and abs(np.interp(hi, t, y) - np.interp(lo, t, y)) > step_ma:
            # Each sample's value from that sample on (a jump at every sample): the kernel follows the
            # command exactly in time, and a line between two samples of a jump would move the jump by
            # half a sample on average (measured: 6 um RMS instead of the 2 um noise on a clean case).
            ts, ys = t[sel], y[sel]
            times += [ts[0]] + [x for x in ts[1:] for _ in (0, 1)]
            values += [ys[0]] + [v for j in range(1, ys.size) for v in (ys[j - 1], ys[j])]
            continue
        if sel.sum() >= 3:
            slope, icpt = np.polyfit(t[sel] - lo, y[sel], 1)
            ends = (icpt, icpt + slope * (hi - lo))
        else:
            ends = (float(np.interp(lo, t, y)), float(np.interp(hi, t, y)))
        times += [lo, hi]
        values += list(ends)
    return np.array(times), np.array(values)


def command_profile(time_s: np.ndarray, command_ma: np.ndarray, name: str, block_s: float = COMMAND_BLOCK_S) -> Profile:
    """A Profile driven by the measured command (see the module docstring), constant supply, dump closed."""
    dt = float(np.median(np.diff(time_s)))
    m = max(1, int(round(block_s / dt)))
    n = (len(time_s) // m) * m
    tb = time_s[:n].reshape(-1, m).mean(axis=1)
    cb = command_ma[:n].reshape(-1, m).mean(axis=1)
    tb = np.concatenate([[time_s[0]], tb, [time_s[-1]]])
    cb = np.concatenate([[cb[0]], cb, [cb[-1]]])
    tol = max(6.0 * noise_sigma(command_ma) / np.sqrt(m), 1e-6)
    knots = tb[_rdp(tb, cb, tol)]
    knots = knots[np.concatenate([[True], np.diff(knots) > 0])]
    t, c = _segment_lines(time_s, command_ma, knots, 2.5 * m * dt, 20.0 * tol)
    c = np.clip(c, 0.0, 24.0)
    return command_input_profile(name, t, c, float(time_s[-1]))


@dataclass
class Test:
    """One measured file: its command profile, the channels to match and the fit/held-out masks (set by the split)."""
    path: str
    time_s: np.ndarray
    command_ma: np.ndarray
    channels: dict                 # column -> measured values
    sigma: dict                    # column -> noise sd (floored by the channel's resolution)
    profile: Profile
    fit_mask: np.ndarray | None = None
    heldout_mask: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    resolution: dict = field(default_factory=dict)  # column -> (step in its unit, "declared" or "default")

    @property
    def key(self) -> str:
        return self.path

    def set_parts(self, fit_parts, held_parts) -> None:
        """The masks of this file's fitted and held-out parts (``sims.diagnose.setup.Part``); refuses too few samples."""
        fit = np.zeros(self.time_s.size, bool)
        held = np.zeros(self.time_s.size, bool)
        for part in fit_parts:
            if part.key == self.key:
                fit |= part.mask(self.time_s)
        for part in held_parts:
            if part.key == self.key:
                held |= part.mask(self.time_s)
        if fit.sum() + held.sum() < MIN_SAMPLES:
            raise InputError(f"{self.path}: {int(fit.sum() + held.sum())} usable samples after the {WARMUP_S} s warm-up, "
                             f"fewer than the {MIN_SAMPLES} needed")
        self.fit_mask, self.heldout_mask = fit, held


def read_command_test(path: str, spec) -> Test:
    """Read and validate one measured file of a command-driven model (measured-data format)."""
    channels = spec.diagnosis.channels
    frame, meta = read_trace(path, min_samples=MIN_SAMPLES, stroke_m=spec.table.by_name[spec.stroke_parameter].default)
    if "command_ma" in frame:
        cmd = frame["command_ma"].to_numpy(float)
    elif "command_frac" in frame:
        cmd = 4.0 + 16.0 * frame["command_frac"].to_numpy(float)
    else:
        raise InputError(f"{path}: column 'reference_m' is for actuators with their own position loop; "
                         f"{spec.name} needs command_ma or command_frac")
    t = frame["time_s"].to_numpy(float)
    if t[0] != 0.0:
        t = t - t[0]
    chans, sig, resolution = {}, {}, {}
    for col in channels:
        if col in frame:
            x = frame[col].to_numpy(float)
            bad = ~np.isfinite(x)
            if bad.any():
                row = int(np.flatnonzero(bad)[0]) + 2
                raise InputError(f"{path}: column '{col}', row {row}: NaN or inf in a measured channel")
            chans[col] = x
            resolution[col] = channel_resolution(str(path), meta, col, x)
            sig[col] = floored_noise_sigma(x, resolution[col][0])
    return Test(str(path), t, cmd, chans, sig, command_profile(t, cmd, Path(path).stem), meta=meta,
                resolution=resolution)


def split_last_fraction(test: Test, _path: str = "") -> float:
    """Where a lone file is split: the last HELDOUT_FRACTION of its time is held out."""
    return test.time_s[-1] * (1.0 - HELDOUT_FRACTION)


def segment_labels(test: Test, stroke_m: float) -> dict:
    """Boolean masks over the samples: where in the test each sample is (for 'where the error concentrates')."""
    t = test.time_s
    c = np.interp(t, test.profile.command_times, test.profile.command_ma)
    rate = np.gradient(c, t) / 16.0  # stroke fraction per second
    moving = np.abs(rate) > 0.02
    fast = np.abs(rate) > 0.8
    sign = np.sign(np.where(moving, rate, 0.0))
    # a reversal: the command starts moving again after a hold or changes direction; 0.4 s after it
    starts = np.flatnonzero(np.diff(moving.astype(int)) == 1) + 1
    changes = np.flatnonzero((sign[1:] * sign[:-1]) < 0) + 1
    rev = np.zeros(t.size, bool)
    for i in np.concatenate([starts, changes]):
        rev |= (t >= t[i]) & (t < t[i] + 0.4)
    after_move = np.zeros(t.size, bool)
    stops = np.flatnonzero(np.diff(moving.astype(int)) == -1) + 1
    for i in stops:
        after_move |= (t >= t[i]) & (t < t[i] + 0.4)
    hold = ~moving & ~after_move
    pos = test.channels["position_m"] / stroke_m
    return {"reversals": rev, "holds": hold, "settling after a move": after_move, "ramps": moving & ~fast & ~rev,
            "fast moves": fast, "lift < 1/3": pos < 1 / 3, "lift 1/3-2/3": (pos >= 1 / 3) & (pos < 2 / 3),
            "lift > 2/3": pos >= 2 / 3}


def to_frame(test: Test) -> pd.DataFrame:
    return pd.DataFrame({"time_s": test.time_s, "command_ma": test.command_ma, **test.channels})
