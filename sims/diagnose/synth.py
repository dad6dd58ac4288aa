"""Synthetic "measured" tests with a hidden effect, an input of ``sims diagnose`` for any model with a diagnosis setup.

``python -m sims.diagnose.synth [--model M] --seed S --out DIR [--effect E] [--set NAME=VALUE]`` (``--seed``,
``--out``, ``--effect`` repeated in step: several cases in one call) (``--model`` as for ``sims diagnose``:
default the model declared for unlabelled data). A model whose setup declares ``synthetic_test`` (a
command-driven rig: sensors, effect ranges, the test pattern) gets the command-test generator below: it
draws one case from the seed (which effect, its magnitude within the detectable range, the baseline knobs
perturbed by a few percent around the parameter table's defaults), simulates it at the kernel's error
control sampled at the rig's rate, adds the rig's measurement noise and quantisation and writes
``DIR/test.csv`` (measured-data format) with its sidecar ``DIR/test.csv.meta.yaml`` (the model and each
channel's ``resolution``, the rig's quantisation step). What was drawn goes to ``DIR/truth.json``, which the diagnosis
never reads: the tests run the generator in a separate process and open the truth only to grade the
verdict. A model whose setup declares its own generator (``synthesise``) gets the remaining arguments.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..parameters import InputError
from .data import command_input_profile

TRUTH_DT_S = None  # the kernel's error control (a fixed step only with --dt)


def points_profile(points, name: str = "synthetic"):
    """A command profile through (time s, command fraction) points."""
    t = np.array([p[0] for p in points], dtype=float)
    ma = 4.0 + 16.0 * np.array([p[1] for p in points], dtype=float)
    return command_input_profile(name, t, ma, float(t[-1]))


def draw_case(spec, seed: int, effect: str | None = "random", fixed: dict | None = None) -> dict:
    """Which effect (None = clean), its parameters and the perturbed baseline, from a seed; ``fixed``
    parameter values replace what is drawn (a given magnitude: ``--set``)."""
    setup = spec.diagnosis
    rig = setup.synthetic_test
    rng = np.random.default_rng(seed)
    names = sorted(rig["effect_ranges"])
    if effect == "random":
        effect = names[rng.integers(len(names))]
    overrides = {}
    for name in setup.baseline:
        nominal = spec.table.by_name[name].default
        overrides[name] = nominal * (1.0 + rng.uniform(-rig["baseline_spread"], rig["baseline_spread"]))
    outside = rig.get("out_of_vocabulary", {})
    if effect is not None and effect not in rig["effect_ranges"] and effect not in outside:
        raise InputError(f"--effect: {effect!r} is neither a candidate ({', '.join(names)}) nor an out-of-vocabulary "
                         f"effect ({', '.join(sorted(outside)) or 'none'})")
    if effect is not None:
        for name, (lo, hi) in {**rig["effect_ranges"], **outside}[effect].items():
            v = np.exp(rng.uniform(np.log(lo), np.log(hi))) if name in rig.get("log_uniform", ()) else rng.uniform(lo, hi)
            if name in rig["signed"] and rng.random() < 0.5:
                v = -v
            overrides[name] = v
    for name, value in (fixed or {}).items():
        overrides[name] = spec.table.check_value(name, value, "--set")
    if effect is not None:
        for dep, (src, offset) in setup.ties.get(effect, {}).items():  # as the fit ties them
            overrides[dep] = overrides[src] + offset
        for dep, (src, factor) in rig.get("out_of_vocabulary_ties", {}).get(effect, {}).items():
            overrides[dep] = overrides[src] * factor
    return {"seed": int(seed), "effect": effect or "none", "overrides": {k: float(v) for k, v in overrides.items()}}


def measure(spec, trace: pd.DataFrame, rng: np.random.Generator) -> pd.DataFrame:
    """Noise and quantisation of the rig's channels."""
    rig = spec.diagnosis.synthetic_test
    out = {"time_s": trace["time_s"].to_numpy()}
    cmd = trace["command_ma"].to_numpy()
    sigma, q = rig["command_noise_ma"]
    out["command_ma"] = np.round((cmd + rng.normal(0, sigma, cmd.size)) / q) * q
    for col, (sigma, q) in rig["sensors"].items():
        x = trace[spec.diagnosis.channels[col]].to_numpy()
        out[col] = np.round((x + rng.normal(0, sigma, x.size)) / q) * q
    return pd.DataFrame(out)


def generate(seed: int, out_dir: str | Path, effect: str | None = "random", points=None, model: str | None = None,
             dt_s: float | None = TRUTH_DT_S, fixed: dict | None = None) -> dict:
    """Write DIR/test.csv (and DIR/truth.json); returns the truth."""
    from ..simulate import simulate
    from .core import resolve
    spec, _setup, _strategy = resolve(model, [])
    rig = spec.diagnosis.synthetic_test
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    case = draw_case(spec, seed, effect, fixed)
    prof = points_profile(points or rig["test_points"]())
    # Sampled at the rig's rate by the kernel's dense output, whatever the step: interpolating a coarser
    # trace afterwards would also interpolate the command across its jumps (a half step at one sample).
    res = simulate(spec.name, prof, overrides=case["overrides"], record=(0,), dt_s=dt_s, sample_rate_hz=rig["sample_rate_hz"])
    if res.status[0] != 0:
        raise RuntimeError(f"case {seed}: the truth simulation failed numerically")
    tr = res.traces[0]
    frame = measure(spec, tr, np.random.default_rng(seed + 1_000_003))
    frame.to_csv(out_dir / "test.csv", index=False, float_format="%.9g")
    # The sidecar says what a rig's data sheet says: the model and each channel's quantisation step.
    sidecar = {"model": spec.name, "resolution": {col: float(q) for col, (_sigma, q) in rig["sensors"].items()}}
    (out_dir / "test.csv.meta.yaml").write_text(yaml.safe_dump(sidecar, sort_keys=False))
    (out_dir / "truth.json").write_text(json.dumps(case, indent=1))
    return case


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    pick = argparse.ArgumentParser(add_help=False)
    pick.add_argument("--model", default=None)
    known, rest = pick.parse_known_args(argv)
    from .core import resolve
    spec, setup, _strategy = resolve(known.model, [])
    if setup.synthetic_test is None:
        if setup.synthesise is None:
            raise SystemExit(f"{spec.name}: its diagnosis setup declares no synthetic runs")
        return setup.synthesise(rest)
    ap = argparse.ArgumentParser(prog="python -m sims.diagnose.synth", description=__doc__.splitlines()[0])
    # Several cases in one call (--seed, --effect and --out repeated, in step): the tests' hidden-effect
    # cases pay the interpreter and kernel start-up (2.5 s of the 5 s a case costs) once.
    ap.add_argument("--seed", type=int, action="append", required=True, help="repeat for several cases")
    ap.add_argument("--out", action="append", required=True, help="one folder per --seed")
    ap.add_argument("--effect", action="append", default=None,
                    help="an effect name, 'none' for a clean case, or 'random' (default); one, or one per --seed")
    ap.add_argument("--duration", type=float, default=None, help="repeat the test pattern up to this many seconds")
    ap.add_argument("--dt", type=float, default=TRUTH_DT_S, help="a fixed integration step of the truth [s] (default: error control)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a parameter value instead of the drawn one (repeat), e.g. the effect's magnitude; "
                         "applies to every case of the call")
    a = ap.parse_args(rest)
    fixed = {}
    for item in a.set:
        name, sep, value = item.partition("=")
        try:
            fixed[name] = float(value)
        except ValueError:
            sep = ""
        if not sep:
            raise InputError(f"--set: expected NAME=VALUE with a number, got {item!r}")
    pts = setup.synthetic_test["test_points"]()
    if a.duration:
        base = list(pts)
        period = base[-1][0]
        k = 1
        while pts[-1][0] < a.duration:
            pts += [(t + k * period, f) for t, f in base[1:]]
            k += 1
        pts = [p for p in pts if p[0] <= a.duration]
    effects = a.effect or ["random"]
    if len(a.out) != len(a.seed) or len(effects) not in (1, len(a.seed)):
        raise InputError(f"--seed, --out (and --effect, if more than one): give one per case; got {len(a.seed)} "
                         f"seeds, {len(a.out)} folders, {len(effects)} effects")
    for seed, out, effect in zip(a.seed, a.out, effects * len(a.seed) if len(effects) == 1 else effects):
        generate(seed, out, None if effect == "none" else effect, pts, model=spec.name, dt_s=a.dt, fixed=fixed)
    return 0


if __name__ == "__main__":
    from ..parameters import InputError
    try:
        raise SystemExit(main())
    except InputError as exc:  # bad input: one line, exit 2
        print(f"python -m sims.diagnose.synth: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
