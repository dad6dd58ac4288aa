"""The EHA calibration runs on the shared bench data: every fit of ``sims diagnose --model eha`` on the three runs.

``python -m sims.validation.eha_calibration [--data-dir ../shared/data/eha] [--out sims/models/eha/calibrated.json]``
``python -m sims.validation.eha_calibration --discover --out docs/eha/discovery.json``: the same fits, then the
discovery of correction terms on top of each (``forward_selection.discover_terms``; docs/models/eha.md).

For each of the shared runs (and one pair) fitted in turn, the others held out: the black box (the bar),
the calibrated baseline and the greedy forward selection of candidate effects of the shared pipeline
(``sims.diagnose.forward_selection`` with the model's ``sims/models/eha/diagnosis.py``), written to
calibrated.json (tests/test_eha.py re-simulates its parameter sets). Every fit from ``--starts`` starts (5: the
eha parameter table's defaults and a Halton design for the baseline, every scan value for an effect; the lowest
fitted cost kept), because from one start the result was the optimiser's path (docs/models/eha.md).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ..diagnose import forward_selection as fs
from ..io import atomic_write_text
from ..parameters import InputError
from ..models import get_model
from ..models.eha.data import controller_from_data, read_run, run_conditions

RUN_NAMES = ("eha_1_4", "eha_3_3", "eha_5_2")
FIT_RUN = "eha_3_3"
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "models" / "eha" / "calibrated.json"
DEFAULT_DATA_DIR = Path(__file__).resolve().parents[3] / "shared" / "data" / "eha"


def spec():
    return get_model("eha")


def whole_runs(names) -> list:
    """The named runs whole (from the eha diagnosis' warm-up on)."""
    return fs.whole_runs(names, spec().diagnosis.warmup_s)


def load_problem(data_dir: str | Path, fit_runs=None, rtol: float | None = None) -> fs.Problem:
    """The three shared runs; the controller is identified on ``fit_runs`` (default: all); ``rtol``: the
    integration's rtol = atol (default: the model's)."""
    runs = [read_run(Path(data_dir) / f"{n}.csv") for n in RUN_NAMES]
    chosen = [r for r in runs if fit_runs is None or r.name in fit_runs]
    return fs.Problem(spec(), runs, controller_from_data(chosen), rtol=rtol)


def load_calibrated(path: str | Path = DEFAULT_OUT) -> dict:
    return json.loads(Path(path).read_text())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sims.validation.eha_calibration", description=__doc__.split("\n\n")[0])
    ap.add_argument("--data-dir", default=str(DEFAULT_DATA_DIR))
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    ap.add_argument("--fit-runs", default=",".join(RUN_NAMES) + ",eha_1_4+eha_5_2",
                    help="comma-separated fit runs, each fitted in turn (a+b: fitted together); the others are held out")
    ap.add_argument("--max-effects", type=int, default=3)
    ap.add_argument("--discover", action="store_true",
                    help="then each named verdict checked against discovery on the baseline, as sims diagnose does, and "
                         "discovery on top of each fit (correction terms)")
    ap.add_argument("--rtol", type=float, default=None, help="rtol = atol of the integration (default: the model's, 5e-6)")
    ap.add_argument("--starts", type=int, default=spec().diagnosis.fit_starts,
                    help="the baseline fitted from this many starts (the defaults, then a Halton design) and, above 1, each "
                         "effect from every scan value, each start restarted until it gains < 0.1 %%, the lowest cost kept "
                         "(default %(default)s, as sims diagnose --model eha; 1: one start; docs/models/eha.md)")
    ap.set_defaults(func=calibrate)
    from ..cli import run_cli  # bad input: one line naming the file or argument, exit 2 (as sims and fmea)
    return run_cli(ap, argv)


def calibrate(args) -> int:
    """Every fit of --fit-runs in turn, the others held out; the JSON written atomically at the end."""
    for name in args.fit_runs.replace("+", ",").split(","):
        if name not in RUN_NAMES:
            raise InputError(f"--fit-runs: {name!r} is not one of the shared runs ({', '.join(RUN_NAMES)})")
    if args.max_effects < 0:
        raise InputError(f"--max-effects: must be >= 0, got {args.max_effects}")
    if not 1 <= args.starts <= 64:
        raise InputError(f"--starts: must be in 1 ... 64, got {args.starts}")
    if args.rtol is not None and not (1e-12 <= args.rtol < 0.1):
        raise InputError(f"--rtol: must be in [1e-12, 0.1), got {args.rtol:g}")
    t0 = time.time()
    out = {"conditions": {}, "black_box": {}, "diagnoses": {}}
    n_sim = 0
    for fit_run in args.fit_runs.split(","):
        fit_runs = fit_run.split("+")
        problem = load_problem(args.data_dir, fit_runs, args.rtol)
        out["conditions"] = {n: run_conditions(r, 0.0) for n, r in problem.runs.items()}
        fit_parts = whole_runs(fit_runs)
        held_parts = whole_runs([n for n in problem.runs if n not in fit_runs])
        bb = fs.fit_black_box_parts(problem.runs, fit_parts)
        bb["fit_rmse_m"] = {p.key: fs.black_box_rmse(problem.runs, p, bb) for p in fit_parts}
        bb["heldout_rmse_m"] = {p.key: fs.black_box_rmse(problem.runs, p, bb) for p in held_parts}
        out["black_box"][fit_run] = bb
        print(f"fit on {fit_run}: black box T = {bb['time_constant_s'] * 1e3:.1f} ms, delay = {bb['delay_s'] * 1e3:.1f} ms, held out "
              + ", ".join(f"{n} {v * 1e3:.3f} mm" for n, v in bb["heldout_rmse_m"].items()))
        d = fs.select(problem, fit_parts, held_parts, args.max_effects, baseline_starts=args.starts)
        d["controller"] = problem.controller
        if args.discover:
            bar = {"heldout_position_rmse_m": float(sum(bb["heldout_rmse_m"].values()) / len(bb["heldout_rmse_m"]))}
            d, found = fs.check_named(problem, fit_parts, held_parts, d, bar, discover=True)
            if found is None:  # no named verdict to check: discovery on top of the selection
                found = fs.discover_terms(problem, fit_parts, held_parts, d, bar)
            if "named_check" in d:
                c = d["named_check"]
                print(f"  {' + '.join(c['effects'])} checked against discovery on the baseline: J {c['heldout_cost']:.2f} vs "
                      f"{c['discovered_on_baseline_heldout_cost']:.2f}: " + ("overruled" if c["overruled"] else "stands"))
            found.pop("_fit")
            d["discovery"] = found
            h = found["heldout"]
            print(f"  discovery: {'; '.join(t['expression'] for t in found['terms']) or 'no term pays'}; held-out J "
                  f"{h['cost_before']:.2f} -> {h['cost_after']:.2f} ({h['gain_pct']:.1f} %), position "
                  f"{h['rmse_before']['position_rmse_m'] * 1e3:.3f} -> {h['rmse_after']['position_rmse_m'] * 1e3:.3f} mm, "
                  f"black box {found['black_box']['heldout_position_rmse_m'] * 1e3:.3f} mm")
        out["diagnoses"][fit_run] = d
        print(f"  verdict {d['cause']}, extended {d['extended']['effects']}: held-out position "
              + ", ".join(f"{k} {v['position_rmse_m'] * 1e3:.3f} mm" for k, v in d["extended"]["heldout"]["parts"].items())
              + f"; gain J {d['gain_pct']:.1f} %, position {d['position_gain_pct']:.1f} %")
        n_sim += problem.n_sim
    out["simulations"] = n_sim
    out["elapsed_s"] = time.time() - t0
    atomic_write_text(Path(args.out), json.dumps(out, indent=1, default=float))
    print(f"wrote {args.out} ({n_sim} variant simulations, {out['elapsed_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
