"""Synthetic "measured" tests with a hidden effect, for the diagnosis tests and the benchmark.

``python -m sims.diagnose.synth --seed S --out DIR`` draws one case from the
seed (which effect, its magnitude within the detectable range below, the
calibrated baseline parameters perturbed by a few percent), simulates it at
the kernel's error control, sampled at 2 kHz, adds measurement noise and quantisation of a
2 kHz rig and writes ``DIR/test.csv`` (measured-data format). What was drawn
goes to ``DIR/truth.json``, which the diagnosis never reads: the tests run the
generator in a separate process and open the truth only to grade the verdict.

Sensors (seed 000 sec. 4: LVDT, load pin, pressure on primary and secondary
oil, 2 kHz): noise sigma and quantisation step per column, see ``SENSORS``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..profiles import Profile
from ..simulate import simulate
from .model_setup import BASELINE, CANDIDATES

SAMPLE_RATE_HZ = 2000.0
TRUTH_DT_S = None  # the kernel's error control (a fixed step only with --dt)

# column: (noise standard deviation, quantisation step), SI units.
SENSORS = {
    "position_m": (2e-6, 1e-6),        # LVDT: 0.004 % of 50 mm noise, 16-bit over 65 mm
    "force_n": (5.0, 0.6),             # load pin: 16-bit over +-20 kN
    "p_sec_pa": (300.0, 15.0),         # secondary oil, 0-10 bar transmitter
    "p_supply_pa": (500.0, 30.0),      # primary oil, 0-20 bar transmitter
}
COMMAND_NOISE_MA = (0.0005, 0.0005)    # the recorded command: the sequencer's digital set point, 16-bit (0.003 % of span)

# Detectable range of each effect: parameter -> (low, high) drawn uniformly (a sign is drawn where stated).
EFFECT_RANGES = {
    "coulomb_friction": {"friction_coulomb_rod_n": (600.0, 1500.0)},
    "stiction": {"friction_breakaway_rod_n": (1200.0, 2200.0)},  # above ~2500 N the rod stick-slips (see README)
    "spool_deadband": {"spool_overlap_m": (1.0e-4, 3.0e-4)},
    "internal_leakage": {"piston_leakage_m3_s_pa": (2.0e-11, 8.0e-11)},
    "decalibration": {"ih_zero_offset_pa": (0.05e5, 0.15e5), "ih_span_factor": (0.9, 1.1), "lvdt_offset_m": (-1e-3, 1e-3)},
    "sensor_lag": {"lvdt_time_constant_s": (0.01, 0.05)},
    "transport_delay": {"command_delay_s": (0.02, 0.08)},
    "supply_pressure_drop": {"supply_drop_fraction": (0.2, 0.4)},
    "steam_force": {"steam_force_closed_n": (1500.0, 4000.0)},
    "spring_loss": {"closing_spring_rate_n_m": (0.5e4, 3.0e4), "closing_spring_preload_n": (800.0, 2000.0)},
    "air_entrainment": {"bulk_modulus_factor": (0.05, 0.07)},
}
SIGNED = {"ih_zero_offset_pa", "steam_force_closed_n"}
BASELINE_SPREAD = 0.03  # baseline parameters drawn uniformly within +-3 % of their design value


def test_points() -> list[tuple[float, float]]:
    """The short ramps-and-holds test (time s, command fraction): fit part to 4.8 s, held-out after."""
    return [(0.0, 0.2), (0.6, 0.2), (2.0, 0.8), (2.8, 0.8), (4.0, 0.3), (4.8, 0.3), (5.6, 0.7), (6.4, 0.7),
            (6.4, 0.4), (7.2, 0.4), (7.8, 0.6), (8.4, 0.6)]


def points_profile(points, name: str = "synthetic") -> Profile:
    t = np.array([p[0] for p in points], dtype=float)
    ma = 4.0 + 16.0 * np.array([p[1] for p in points], dtype=float)
    end = float(t[-1])
    return Profile(name=name, settings={}, duration_s=end, command_times=t, command_ma=ma,
                   supply_times=np.array([0.0, end]), supply_factor=np.ones(2),
                   dump_times=np.array([0.0, end]), dump_open=np.zeros(2))


def draw_case(seed: int, effect: str | None = "random") -> dict:
    """Which effect (None = clean), its parameters and the perturbed baseline, from a seed."""
    rng = np.random.default_rng(seed)
    names = sorted(EFFECT_RANGES)
    if effect == "random":
        effect = names[rng.integers(len(names))]
    overrides = {}
    for name, spec in BASELINE.items():
        overrides[name] = spec["nominal"] * (1.0 + rng.uniform(-BASELINE_SPREAD, BASELINE_SPREAD))
    if effect is not None:
        for name, (lo, hi) in EFFECT_RANGES[effect].items():
            v = rng.uniform(lo, hi)
            if name in SIGNED and rng.random() < 0.5:
                v = -v
            overrides[name] = v
        if effect == "coulomb_friction":  # packing friction raises sliding and break-away alike
            overrides["friction_breakaway_rod_n"] = overrides["friction_coulomb_rod_n"]
    return {"seed": int(seed), "effect": effect or "none", "overrides": {k: float(v) for k, v in overrides.items()}}


def measure(trace: pd.DataFrame, rng: np.random.Generator) -> pd.DataFrame:
    """Noise and quantisation of the rig's channels."""
    out = {"time_s": trace["time_s"].to_numpy()}
    cmd = trace["command_ma"].to_numpy()
    sigma, q = COMMAND_NOISE_MA
    out["command_ma"] = np.round((cmd + rng.normal(0, sigma, cmd.size)) / q) * q
    sources = {"position_m": "lvdt_position_m", "force_n": "force_n", "p_sec_pa": "p_sec_pa", "p_supply_pa": "p_supply_pa"}
    for col, src in sources.items():
        sigma, q = SENSORS[col]
        x = trace[src].to_numpy()
        out[col] = np.round((x + rng.normal(0, sigma, x.size)) / q) * q
    return pd.DataFrame(out)


def generate(seed: int, out_dir: str | Path, effect: str | None = "random", points=None, model: str = "st_lp",
             dt_s: float | None = TRUTH_DT_S) -> dict:
    """Write DIR/test.csv (and DIR/truth.json); returns the truth."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    case = draw_case(seed, effect)
    prof = points_profile(points or test_points())
    # Sampled at the rig's 2 kHz by the kernel's dense output, whatever the step: interpolating a coarser
    # trace afterwards would also interpolate the command across its jumps (a half step at one sample).
    res = simulate(model, prof, overrides=case["overrides"], record=(0,), dt_s=dt_s, sample_rate_hz=SAMPLE_RATE_HZ)
    if res.status[0] != 0:
        raise RuntimeError(f"case {seed}: the truth simulation failed numerically")
    tr = res.traces[0]
    frame = measure(tr, np.random.default_rng(seed + 1_000_003))
    frame.to_csv(out_dir / "test.csv", index=False, float_format="%.9g")
    (out_dir / "truth.json").write_text(json.dumps(case, indent=1))
    return case


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--effect", default="random", help="an effect name, 'none' for a clean case, or 'random'")
    ap.add_argument("--duration", type=float, default=None, help="repeat the test pattern up to this many seconds")
    ap.add_argument("--dt", type=float, default=TRUTH_DT_S, help="a fixed integration step of the truth [s] (default: error control)")
    a = ap.parse_args(argv)
    pts = test_points()
    if a.duration:
        base = list(pts)
        period = base[-1][0]
        k = 1
        while pts[-1][0] < a.duration:
            pts += [(t + k * period, f) for t, f in base[1:]]
            k += 1
        pts = [p for p in pts if p[0] <= a.duration]
    generate(a.seed, a.out, None if a.effect == "none" else a.effect, pts, dt_s=a.dt)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
