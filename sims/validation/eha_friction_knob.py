"""Is eha's discovered friction free of numerical knobs? The discovery check of tests/test_eha.py, repeated with
the rod friction's one regularisation changed in the data and in the model, and with the diagnosis's tolerance
tightened.

``python -m sims.validation.eha_friction_knob [--factors 1 0.1] [--tolerances 5e-7] [--json OUT]``

The check (``tests/test_eha.py::test_discovery_finds_friction_rising_along_the_stroke``): synthetic runs of
``synth.py``'s ``position_friction`` (-6000 N sgn(v) y/stroke inside the elasto-plastic law), calibrated at
6 kN / 2 kN and held out at 9.5 kN / 5 kN, ``diagnose(..., max_effects=1)``. For each factor the table default
of ``friction_loading_velocity_m_s`` (the C2 rounding of the plastic flow's start at v = 0, docs/friction.md)
is multiplied by it before the runs are generated and diagnosed; for each tolerance the diagnosis integrates at
rtol = atol = it instead of the model's default (5e-6; the data's truth is at 1e-8 in every case, synth.py).
One case per worker process (each its own interpreter, so the change stays in that process). Printed per
case: the verdict, the discovered terms with their sds, the held-out J gain and the share of the cost above the
noise it removes.

Before 2026-12-24 eha's friction was the regularised sgn(v) of ``friction_force``: the same check moved the
coefficient by about 4 % per halving of its smoothing velocity and named ``transport_delay`` at a quarter
of it (docs/models/eha.md).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

KNOB = "friction_loading_velocity_m_s"


def _one(case: tuple) -> dict:
    factor, tolerance = case
    os.environ["NUMBA_NUM_THREADS"] = "1"
    from ..diagnose.core import diagnose
    from ..models import get_model
    from ..models.eha import synth
    from ..simulate import default_tolerances

    spec = get_model("eha")
    if tolerance is not None:
        object.__setattr__(spec, "default_tolerance", tolerance)  # this process's diagnosis (Problem reads it)
    table = spec.table
    row = table.by_name[KNOB]
    changed = dataclasses.replace(row, default=row.default * factor)
    table.parameters[table.names.index(KNOB)] = changed
    table.by_name[KNOB] = changed
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        fit, held = Path(tmp) / "fit.csv", Path(tmp) / "held.csv"
        synth.make_run(fit, "position_friction", 6000.0, 2000.0, seed=1)
        synth.make_run(held, "position_friction", 9500.0, 5000.0, seed=2)
        r = diagnose([str(fit)], "eha", [str(held)], max_effects=1)
    d = r.get("discovery") or {}
    terms = [{"parameter": t["parameter"], "coefficient": t["coefficient"], "sd": t["sd"]}
             for site in d.get("terms", []) for t in site["terms"]]
    held_out = d.get("heldout", {})
    return {"factor": factor, KNOB: changed.default, "tolerance": default_tolerances(spec)[0], "cause": r["cause"], "terms": terms,
            "gain_pct": held_out.get("gain_pct"), "excess_removed": held_out.get("excess_removed"),
            "seconds": time.perf_counter() - t0}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sims.validation.eha_friction_knob", description=__doc__.splitlines()[0])
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.1], help="multipliers of the loading velocity")
    ap.add_argument("--tolerances", type=float, nargs="*", default=[5e-7],
                    help="rtol = atol of the diagnosis, each at the default loading velocity")
    ap.add_argument("--json", type=Path)
    ap.set_defaults(func=compare)
    from ..cli import run_cli  # bad input: one line naming the argument, exit 2 (as sims and fmea)
    return run_cli(ap, argv)


def compare(args) -> int:
    """Every case in a worker process; the table printed, the rows written to --json (atomically)."""
    from ..io import atomic_write_text
    from ..models import get_model
    from ..parameters import InputError

    row = get_model("eha").table.by_name[KNOB]
    for f in args.factors:
        if not (math.isfinite(f) and row.min <= row.default * f <= row.max):
            raise InputError(f"--factors: {f:g} puts {KNOB} at {row.default * f:g} m/s, outside its range "
                             f"[{row.min:g}, {row.max:g}]")
    for t in args.tolerances:
        if not (1e-12 <= t < 0.1):
            raise InputError(f"--tolerances: must be in [1e-12, 0.1), got {t:g}")
    if args.json is not None and not args.json.parent.is_dir():
        raise InputError(f"--json: folder {args.json.parent} does not exist")
    cases = [(f, None) for f in args.factors] + [(1.0, t) for t in args.tolerances]
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(min(len(cases), os.cpu_count() or 1), mp_context=context) as pool:
        rows = list(pool.map(_one, cases))
    if args.json:
        atomic_write_text(args.json, json.dumps(rows, indent=1))
    for r in rows:
        terms = ", ".join(f"{t['parameter']} = {t['coefficient']:.1f} +- {t['sd']:.2g}" for t in r["terms"]) or "-"
        gain = "-" if r["gain_pct"] is None else f"{r['gain_pct']:.1f} %"
        excess = "-" if r["excess_removed"] is None else f"{r['excess_removed']:.2f}"
        print(f"{KNOB} x {r['factor']:g} ({r[KNOB]:.3g} m/s), rtol = atol {r['tolerance']:g}: {r['cause']}; {terms}; held-out J gain {gain}, "
              f"of the excess {excess} ({r['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
